#!/usr/bin/env bash
# A single-node Slurm cluster on this machine, for trying the job-array scripts beside this
# file (and for the test that does so) without a real cluster:
#
#   tools/slurm/cluster.sh start    # installs the packages if missing, starts the daemons
#   tools/slurm/cluster.sh status   # exit 0 when the cluster answers
#   tools/slurm/cluster.sh stop     # stops every daemon it started, by its PID
#   eval "$(tools/slurm/cluster.sh env)"   # SLURM_CONF and STOPGO_SLURM for this shell
#
# Everything lives in one state folder, $STOPGO_SLURM (default: stopgo-slurm in $TMPDIR or
# /tmp): the configuration, munge's own key and socket (the machine's munge, if any, is left
# alone), the daemons' PID files, logs and spool. Slurm's clients find this cluster through
# SLURM_CONF=$STOPGO_SLURM/slurm.conf; the daemons listen on 127.0.0.1 only.
#
# start and stop are idempotent: start on a running cluster only checks it, stop on a stopped
# one does nothing. start exits 3, with one line saying why, when the packages are missing and
# apt-get is not there to install them (a machine that is not Debian-like); any other failure
# is exit 1 with the daemons' logs.
#
# The settings are the few a node without systemd, cgroups or a database needs:
# proctrack/linuxproc and task/none (no cgroups), select/cons_tres with CR_Core (a task gets
# whole cores), no accounting (so no sacct: ask squeue and `scontrol show job`), and the node
# line as `slurmd -C` reports this machine.
set -euo pipefail

STATE="${STOPGO_SLURM:-${TMPDIR:-/tmp}/stopgo-slurm}"
PACKAGES=(slurmctld slurmd slurm-client munge)

say() { echo "slurm-cluster: $*" >&2; }

usage() {
  echo "usage: $0 start|stop|status|env" >&2
  exit 2
}

have_packages() {
  command -v slurmctld >/dev/null && command -v slurmd >/dev/null \
    && command -v sbatch >/dev/null && command -v munged >/dev/null
}

install_packages() {
  have_packages && return 0
  if ! command -v apt-get >/dev/null; then
    say "skipped: Slurm is not installed and there is no apt-get to install ${PACKAGES[*]}"
    exit 3
  fi
  say "installing ${PACKAGES[*]}"
  local log="${TMPDIR:-/tmp}/stopgo-slurm-apt.log"
  # The packages' own start scripts may try to start the system daemons; those have no
  # configuration here and are not used.
  if ! { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
    --no-install-recommends "${PACKAGES[@]}"; } >"$log" 2>&1; then
    cat "$log" >&2
    say "apt-get could not install ${PACKAGES[*]}"
    exit 1
  fi
  have_packages || { say "installed, but the commands are not on PATH"; exit 1; }
}

# The PID in FILE when that process is alive.
alive_pid() {
  local file=$1 pid
  [ -s "$file" ] || return 1
  pid=$(cat "$file")
  [ -n "$pid" ] && kill -0 "$pid" 2>/dev/null && echo "$pid"
}

export_env() {
  export SLURM_CONF="$STATE/slurm.conf"
  export STOPGO_SLURM="$STATE"
}

# Up when all three daemons are alive and the controller reports the node ready. The PIDs
# are checked first: a client asking a controller that is not there retries for a minute.
answers() {
  export_env
  alive_pid "$STATE/munge/munged.pid" >/dev/null && alive_pid "$STATE/slurmctld.pid" >/dev/null \
    && alive_pid "$STATE/slurmd.pid" >/dev/null \
    && timeout 10 scontrol ping 2>/dev/null | grep -q 'is UP' \
    && timeout 10 sinfo -h -N -o '%t' 2>/dev/null | grep -qE '^(idle|mix|alloc)'
}

# The first port from $1 up that nothing on 127.0.0.1 listens on (so a second cluster, with
# another state folder, can run beside this one).
free_port() {
  local p=$1
  while (exec 3<>"/dev/tcp/127.0.0.1/$p") 2>/dev/null; do p=$((p + 1)); done
  echo "$p"
}

write_config() {
  local node user ctld_port slurmd_port
  ctld_port=$(free_port 16817)
  slurmd_port=$(free_port $((ctld_port + 1)))
  # The first line of `slurmd -C` is this machine's node line (CPUs, sockets, cores,
  # threads, memory); the second is its uptime.
  node=$(slurmd -C | head -n 1)
  user=$(id -un)
  mkdir -p "$STATE"/{munge,ctld,spool,log}
  # Clients of any user may reach munge's socket; the key itself is the owner's alone.
  chmod 755 "$STATE"
  chmod 711 "$STATE/munge"
  cat >"$STATE/slurm.conf" <<EOF
# Written by tools/slurm/cluster.sh: a single-node cluster on the loopback address.
ClusterName=stopgo
SlurmctldHost=localhost(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=$user
SlurmdUser=$user
AuthType=auth/munge
AuthInfo=socket=$STATE/munge/munge.socket
CredType=cred/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
MpiDefault=none
MailProg=/bin/true
ReturnToService=2
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
StateSaveLocation=$STATE/ctld
SlurmdSpoolDir=$STATE/spool
SlurmctldPidFile=$STATE/slurmctld.pid
SlurmdPidFile=$STATE/slurmd.pid
SlurmctldLogFile=$STATE/log/slurmctld.log
SlurmdLogFile=$STATE/log/slurmd.log
$node NodeAddr=127.0.0.1 State=UNKNOWN
PartitionName=main Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF
}

show_logs() {
  local f
  for f in "$STATE"/log/*.log; do
    [ -f "$f" ] || continue
    echo "--- $f (last lines)" >&2
    tail -n 20 "$f" >&2
  done
}

fail() {
  say "$*"
  show_logs
  stop
  exit 1
}

start() {
  install_packages
  if answers; then
    say "already running ($STATE)"
    return 0
  fi
  # Something half up (a daemon died): start again from a clean set of daemons.
  stop
  write_config
  if [ ! -s "$STATE/munge/munge.key" ]; then
    (umask 077 && dd if=/dev/urandom of="$STATE/munge/munge.key" bs=1024 count=1 status=none)
  fi
  # --force: munged refuses a socket under a world-writable folder such as /tmp even with
  # its sticky bit; the key and the socket are in a private folder below it.
  munged --force --socket="$STATE/munge/munge.socket" --key-file="$STATE/munge/munge.key" \
    --pid-file="$STATE/munge/munged.pid" --log-file="$STATE/log/munged.log" \
    --seed-file="$STATE/munge/munged.seed" \
    || fail "munged did not start"
  export_env
  slurmctld -f "$SLURM_CONF" || fail "slurmctld did not start"
  slurmd -f "$SLURM_CONF" || fail "slurmd did not start"
  for _ in $(seq 1 100); do
    if answers; then
      say "running ($STATE): $(sinfo -h -N -o '%N %c CPUs %t')"
      return 0
    fi
    sleep 0.1
  done
  fail "the cluster did not answer within 10 s"
}

stop() {
  local name file pid jobs
  # Jobs first, so that no job step outlives its daemons.
  if answers; then
    jobs=$(timeout 10 squeue -h -o '%A' 2>/dev/null | tr '\n' ' ' || true)
    if [ -n "${jobs// /}" ]; then
      say "cancelling the jobs still queued: $jobs"
      # shellcheck disable=SC2086 # one word per job id
      timeout 10 scancel $jobs || true
      for _ in $(seq 1 100); do
        [ -z "$(timeout 10 squeue -h -o '%A' 2>/dev/null)" ] && break
        sleep 0.1
      done
    fi
  fi
  for name in slurmd slurmctld munge/munged; do
    file="$STATE/$name.pid"
    pid=$(alive_pid "$file") || { rm -f "$file"; continue; }
    kill "$pid" 2>/dev/null || true
    for _ in $(seq 1 100); do
      kill -0 "$pid" 2>/dev/null || break
      sleep 0.1
    done
    if kill -0 "$pid" 2>/dev/null; then
      say "${name##*/} ($pid) ignored SIGTERM for 10 s: killing it"
      kill -9 "$pid" 2>/dev/null || true
    fi
    rm -f "$file"
  done
}

status() {
  if answers; then
    echo "running ($STATE)"
    sinfo -N
  else
    echo "not running ($STATE)"
    return 1
  fi
}

case "${1:-}" in
  start) start ;;
  stop) stop; say "stopped ($STATE)" ;;
  status) status ;;
  env) echo "export SLURM_CONF='$STATE/slurm.conf' STOPGO_SLURM='$STATE'" ;;
  *) usage ;;
esac
