#!/usr/bin/env bash
# Runs a sharded stopgo command (`sweep`, `design`) on Slurm: one job array of shards and one
# merge job that starts when every shard has finished well; waits for both and reports.
# Called by sweep.sh and design.sh beside this file, which say what each command takes:
#
#   array.sh COMMAND INPUT OUT.csv [--tasks N] [--timeout S] [--work DIR] [--no-wait]
#            [sbatch options ...] [-- COMMAND options ...]
#
# Task K of N runs, on the node, in bash:
#   stopgo COMMAND INPUT [options] --shard K/N --out DIR/parts/part-K.csv --resume
#          --threads $SLURM_CPUS_PER_TASK
# and the merge job:
#   stopgo COMMAND INPUT [options] --merge DIR/parts/part-0.csv ... --out OUT.csv
#
# What the plain recipe misses, and this script does:
# - Slurm opens a task's log before the task starts: a missing log folder fails every task
#   with no log anywhere, and a missing parts folder makes stopgo refuse its --out. Both are
#   made here, on the submitting host (DIR must be on a file system the nodes share).
# - --requeue with --open-mode=append: a requeued task (node failure, preemption, `scontrol
#   requeue`) resumes its partial file, and its log keeps what the killed attempt wrote.
#   Slurm holds a requeued task back before starting it again (two minutes by default);
#   `scontrol update JobId=<job>_<K> StartTime=now` lets it go at once.
# - Tasks are not bound to CPUs: stopgo is told its share, --threads $SLURM_CPUS_PER_TASK
#   (default --cpus-per-task=1; ask for more with the sbatch option). A task that asks for
#   more than any node has is accepted by sbatch and pends forever: the wait stops at once on
#   such a reason (PartitionConfig and the like), cancels both jobs and says why.
# - The job scripts are bash files, not `--wrap` (that runs /bin/sh).
# - No accounting is assumed (no sacct): the wait polls squeue and reads the final states
#   from `scontrol show job`, which keeps finished jobs for MinJobAge (five minutes by
#   default). `sbatch --wait` is not used: it polls slowly.
#
# Exit status: 0 when OUT.csv is written, 1 when a job failed or the wait timed out (the
# failed tasks are named with the end of their logs), 2 for bad arguments.
set -euo pipefail

say() { echo "stopgo-slurm: $*"; }
die() {
  echo "stopgo-slurm: error: $*" >&2
  exit 2
}

[ $# -ge 3 ] || die "usage: $0 COMMAND INPUT OUT.csv [--tasks N] [--timeout S] [--work DIR] [--no-wait] [sbatch options] [-- COMMAND options]"
cmd=$1 input=$2 out=$3
shift 3

tasks=4
timeout_s=86400
work=""
wait=1
sbatch_opts=()
cmd_opts=()
while [ $# -gt 0 ]; do
  case "$1" in
    --tasks) [ $# -ge 2 ] || die "--tasks needs a number"; tasks=$2; shift 2 ;;
    --tasks=*) tasks=${1#*=}; shift ;;
    --timeout) [ $# -ge 2 ] || die "--timeout needs seconds"; timeout_s=$2; shift 2 ;;
    --timeout=*) timeout_s=${1#*=}; shift ;;
    --work) [ $# -ge 2 ] || die "--work needs a folder"; work=$2; shift 2 ;;
    --work=*) work=${1#*=}; shift ;;
    --no-wait) wait=0; shift ;;
    --) shift; cmd_opts=("$@"); break ;;
    *) sbatch_opts+=("$1"); shift ;;
  esac
done

[[ "$tasks" =~ ^[1-9][0-9]*$ ]] || die "--tasks must be a whole number of at least 1, not '$tasks'"
[[ "$timeout_s" =~ ^[1-9][0-9]*$ ]] || die "--timeout must be a whole number of seconds, not '$timeout_s'"
command -v stopgo >/dev/null || die "stopgo is not on PATH"
command -v sbatch >/dev/null || die "sbatch is not on PATH (no Slurm client here)"
[ -f "$input" ] || die "$input: no such file"
[ -e "$out" ] && die "$out exists: remove it or name another output"

abs() { (cd "$(dirname "$1")" && echo "$PWD/$(basename "$1")"); }
mkdir -p "$(dirname "$out")"
input=$(abs "$input")
out=$(abs "$out")
[ -n "$work" ] || work="${out%.csv}.slurm"
mkdir -p "$work/parts" "$work/logs"
work=$(cd "$work" && pwd)

if [ "$cmd" = sweep ]; then
  # Each task checks only its own shard: check every run once here, where a bad value costs
  # nothing but this message.
  stopgo sweep "$input" --check "${cmd_opts[@]}" >"$work/check.txt" \
    || die "stopgo sweep $input --check failed: nothing submitted"
  say "$(head -n 1 "$work/check.txt")"
fi

cat >"$work/task.sh" <<'EOF'
#!/bin/bash
# One shard of a stopgo command: task K of a Slurm job array (written by tools/slurm/array.sh).
set -euo pipefail
cmd=$1 input=$2 work=$3 tasks=$4
shift 4
k=${SLURM_ARRAY_TASK_ID:?not a task of a job array}
echo "stopgo-slurm: task $k/$tasks on $(hostname), restart ${SLURM_RESTART_COUNT:-0}, $(date -u +%FT%TZ)"
exec stopgo "$cmd" "$input" "$@" --shard "$k/$tasks" --out "$work/parts/part-$k.csv" \
  --resume --threads "${SLURM_CPUS_PER_TASK:-1}"
EOF
cat >"$work/merge.sh" <<'EOF'
#!/bin/bash
# Joins the shards of a stopgo command in run order (written by tools/slurm/array.sh).
set -euo pipefail
cmd=$1 input=$2 work=$3 tasks=$4 out=$5
shift 5
parts=()
for ((k = 0; k < tasks; k++)); do parts+=("$work/parts/part-$k.csv"); done
exec stopgo "$cmd" "$input" "$@" --merge "${parts[@]}" --out "$out"
EOF

name="stopgo-$cmd-$(basename "${out%.csv}")"
array=$(sbatch --parsable --job-name="$name" --array="0-$((tasks - 1))" --requeue \
  --open-mode=append --cpus-per-task=1 --output="$work/logs/task-%a.log" \
  "${sbatch_opts[@]}" "$work/task.sh" "$cmd" "$input" "$work" "$tasks" "${cmd_opts[@]}") \
  || die "sbatch refused the array"
array=${array%%;*}
merge=$(sbatch --parsable --job-name="$name-merge" --dependency="afterok:$array" \
  --kill-on-invalid-dep=yes --open-mode=append --cpus-per-task=1 \
  --output="$work/logs/merge.log" "${sbatch_opts[@]}" \
  "$work/merge.sh" "$cmd" "$input" "$work" "$tasks" "$out" "${cmd_opts[@]}") \
  || { scancel "$array"; die "sbatch refused the merge job (array $array cancelled)"; }
merge=${merge%%;*}
echo "array=$array merge=$merge tasks=$tasks" >"$work/jobs"
say "array job $array ($tasks tasks), merge job $merge; logs in $work/logs"
[ "$wait" = 1 ] || exit 0

trap 'say "interrupted: jobs $array and $merge stay queued (scancel $array $merge stops them)"; exit 1' INT TERM

final_state() {
  case "$1" in
    COMPLETED | FAILED | CANCELLED* | TIMEOUT | OUT_OF_MEMORY | NODE_FAIL | BOOT_FAIL | DEADLINE) return 0 ;;
    *) return 1 ;;
  esac
}

# Polls every STOPGO_SLURM_POLL_S seconds (default 2) until every task and the merge job are
# in a final state; says so when the counts change.
start=$(date +%s)
poll_s=${STOPGO_SLURM_POLL_S:-2}
last=""
while :; do
  if lines=$(squeue -h -r -t all -j "$array,$merge" -o '%i %T %r' 2>/dev/null); then
    pending=0 running=0 done=0 open=0
    while read -r id state reason; do
      [ -n "$id" ] || continue
      case "$reason" in
        PartitionConfig | PartitionNodeLimit | PartitionTimeLimit | BadConstraints)
          say "job $id can never start here ($reason): it asks for more than any node or the partition gives" \
            "(the largest node has $(sinfo -h -o %c 2>/dev/null | sort -n | tail -n 1) CPUs; see --cpus-per-task)"
          scancel "$array" "$merge" || true
          say "jobs $array and $merge cancelled"
          exit 1
          ;;
      esac
      case "$state" in
        PENDING | REQUEUED | REQUEUE_HOLD | REQUEUE_FED) pending=$((pending + 1)); open=1 ;;
        RUNNING | COMPLETING | CONFIGURING) running=$((running + 1)); open=1 ;;
        *) if final_state "$state"; then done=$((done + 1)); else open=1; fi ;;
      esac
    done <<<"$lines"
    now="$running running, $pending pending, $done finished (of $((tasks + 1)) jobs)"
    [ "$now" = "$last" ] || say "$now"
    last=$now
    [ "$open" = 0 ] && [ "$done" -gt 0 ] && break
  fi
  if [ $(($(date +%s) - start)) -ge "$timeout_s" ]; then
    say "timed out after $timeout_s s: jobs $array and $merge stay queued (scancel $array $merge stops them)"
    exit 1
  fi
  sleep "$poll_s"
done

# One `scontrol show job -o` line per array task (and one for the merge job).
field() { grep -o " $1=[^ ]*" | head -n 1 | cut -d= -f2-; }
failed=0
while read -r line; do
  [ -n "$line" ] || continue
  k=$(field ArrayTaskId <<<" $line")
  state=$(field JobState <<<" $line")
  code=$(field ExitCode <<<" $line")
  [ "$state" = COMPLETED ] && continue
  failed=$((failed + 1))
  say "task $k: $state (exit code $code); the end of $work/logs/task-$k.log:"
  tail -n 20 "$work/logs/task-$k.log" 2>/dev/null | sed 's/^/    /' || true
done < <(scontrol show job -o "$array")
merge_state=$(scontrol show job -o "$merge" | field JobState)
elapsed=$(($(date +%s) - start))
if [ "$failed" -gt 0 ]; then
  say "$failed of $tasks tasks failed; the merge job is $merge_state; the shards done are in $work/parts"
  exit 1
fi
if [ "$merge_state" != COMPLETED ] || [ ! -f "$out" ]; then
  say "the merge job $merge is $merge_state; the end of $work/logs/merge.log:"
  tail -n 20 "$work/logs/merge.log" 2>/dev/null | sed 's/^/    /' || true
  exit 1
fi
say "$out written: $tasks tasks and the merge in $elapsed s from submission"
