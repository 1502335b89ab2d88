#!/usr/bin/env bash
# A `stopgo sweep` on Slurm: the shards as a job array, then a merge job, waited for.
#
#   tools/slurm/sweep.sh SWEEP.json OUT.csv [--tasks N] [--timeout S] [--work DIR] [--no-wait]
#                        [sbatch options ...]
#
# --tasks N    shards, one array task each (default 4)
# --timeout S  give up waiting after S seconds (default a day); the jobs stay queued
# --work DIR   the shards' files (parts/part-K.csv) and logs (logs/task-K.log, logs/merge.log),
#              on a file system the nodes share (default: OUT.slurm beside OUT.csv)
# --no-wait    submit and exit (DIR/jobs names the two jobs)
# Any other option goes to both sbatch calls: --cpus-per-task=8 (each task runs stopgo with
# that many threads), --partition=..., --time=..., --account=...
#
# Every run of the sweep is checked on this host first (`stopgo sweep SWEEP.json --check`).
# Each task runs `stopgo sweep SWEEP.json --shard K/N --out DIR/parts/part-K.csv --resume
# --threads $SLURM_CPUS_PER_TASK` (a requeued task continues its partial file); the merge job
# runs `stopgo sweep SWEEP.json --merge DIR/parts/part-*.csv --out OUT.csv`, byte for byte the
# single-process sweep. stopgo must be on PATH on the nodes (the job inherits this PATH).
# See array.sh for the details and docs/scale.md for a worked example.
exec "$(dirname "$0")/array.sh" sweep "$@"
