#!/usr/bin/env bash
# A `stopgo design` on Slurm: the shards as a job array, then a merge job, waited for.
#
#   tools/slurm/design.sh SCENARIO.json OUT.csv [--tasks N] [--timeout S] [--work DIR]
#                         [--no-wait] [sbatch options ...] [-- design options ...]
#
# The options before `--` are those of sweep.sh (tasks, timeout, work folder, sbatch options);
# the design options after it are given to every task and to the merge:
#   task K:  stopgo design SCENARIO.json [design options] --shard K/N
#                   --out DIR/parts/part-K.csv --resume --threads $SLURM_CPUS_PER_TASK
#   merge:   stopgo design SCENARIO.json [design options] --merge DIR/parts/part-*.csv
#                   --out OUT.csv
#
# Not yet tried: it is written for the shard and merge flags of `design` as they are planned
# to mirror `sweep`'s, and no stopgo built from this tree has them yet. The job array,
# the merge job and the wait are the same code as sweep.sh's (array.sh), which the test
# suite runs on a real single-node Slurm cluster.
exec "$(dirname "$0")/array.sh" design "$@"
