#!/usr/bin/env bash
# Starts a one-machine Slurm cluster (munged, slurmctld, slurmd on 127.0.0.1) for
# tests and for trying docs/cluster.md without a real cluster.
#
#   scripts/slurm-up.sh [DIR]        # DIR defaults to /tmp/dexspace-slurm
#   export SLURM_CONF=DIR/slurm.conf # printed on the last line; or `. DIR/env.sh`
#
# Idempotent: installs Debian's slurm-wlm and munge only when they are missing,
# reuses daemons that are already running from DIR, and returns once `sinfo`
# shows the node idle. Every file it writes (configs, munge key, state, logs,
# pid files) lives in DIR. scripts/slurm-down.sh DIR stops what it started.
# Ports: DEXSPACE_SLURMCTLD_PORT (16817) and DEXSPACE_SLURMD_PORT (16818).
set -euo pipefail

DIR="${1:-/tmp/dexspace-slurm}"
CTLD_PORT="${DEXSPACE_SLURMCTLD_PORT:-16817}"
SLURMD_PORT="${DEXSPACE_SLURMD_PORT:-16818}"
# Bounded waits (seconds).
DAEMON_WAIT=30
IDLE_WAIT=60

say() { echo "slurm-up: $*" >&2; }
die() { echo "slurm-up: error: $*" >&2; exit 1; }

# Waits up to $1 seconds for the command "${@:2}" to succeed.
wait_for() {
    local limit=$1; shift
    local start=$SECONDS
    until "$@" >/dev/null 2>&1; do
        if (( SECONDS - start >= limit )); then return 1; fi
        sleep 0.5
    done
}

# True if the pid file $1 names a live process called like the file (a recycled
# pid of some other program does not count).
alive() {
    local pid
    [[ -s "$1" ]] || return 1
    pid="$(cat "$1")"
    [[ "$pid" =~ ^[0-9]+$ ]] && [[ "$(cat "/proc/$pid/comm" 2>/dev/null)" == "$(basename "$1" .pid)" ]]
}

# --- packages -------------------------------------------------------------
missing=()
command -v munged >/dev/null || missing+=(munge)
for exe in slurmctld slurmd sbatch; do
    if ! command -v "$exe" >/dev/null; then missing+=(slurm-wlm); break; fi
done
if (( ${#missing[@]} > 0 )); then
    (( EUID == 0 )) || die "missing ${missing[*]} and not root: install them with apt-get"
    say "installing ${missing[*]}"
    export DEBIAN_FRONTEND=noninteractive
    apt-get install -y --no-install-recommends "${missing[@]}" >"${TMPDIR:-/tmp}/dexspace-slurm-apt.log" 2>&1 \
        || { apt-get update >/dev/null 2>&1 && apt-get install -y --no-install-recommends "${missing[@]}" \
                >"${TMPDIR:-/tmp}/dexspace-slurm-apt.log" 2>&1; } \
        || die "apt-get install ${missing[*]} failed (log: ${TMPDIR:-/tmp}/dexspace-slurm-apt.log)"
fi
(( EUID == 0 )) || die "the daemons run as root (SlurmUser=root); run this script as root"

# --- folders and configuration -------------------------------------------
mkdir -p "$DIR"
DIR="$(cd "$DIR" && pwd)"
mkdir -p "$DIR"/{munge,state,spool,log,run}
chmod 0700 "$DIR/munge"
NODE="$(hostname -s)"
CPUS="$(nproc)"
MEM_MB="$(awk '/MemTotal/ {print int($2 / 1024)}' /proc/meminfo)"
CONF="$DIR/slurm.conf"
SOCKET="$DIR/munge/munge.socket"

cat >"$CONF.new" <<CONF
# Written by scripts/slurm-up.sh: a one-machine cluster on 127.0.0.1.
ClusterName=dexspace
SlurmctldHost=$NODE(127.0.0.1)
SlurmctldPort=$CTLD_PORT
SlurmdPort=$SLURMD_PORT
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$SOCKET
StateSaveLocation=$DIR/state
SlurmdSpoolDir=$DIR/spool
SlurmctldPidFile=$DIR/run/slurmctld.pid
SlurmdPidFile=$DIR/run/slurmd.pid
SlurmctldLogFile=$DIR/log/slurmctld.log
SlurmdLogFile=$DIR/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
SlurmctldTimeout=30
SlurmdTimeout=30
InactiveLimit=0
KillWait=5
MinJobAge=300
NodeName=$NODE NodeAddr=127.0.0.1 CPUs=$CPUS RealMemory=$MEM_MB State=UNKNOWN
PartitionName=local Nodes=$NODE Default=YES MaxTime=INFINITE State=UP
CONF
cat >"$DIR/cgroup.conf.new" <<CONF
# slurm 22.05 refuses CgroupPlugin=disabled; task/none and proctrack/linuxproc never use it.
CgroupPlugin=autodetect
IgnoreSystemd=yes
CONF
# A changed configuration means the running daemons must restart.
changed=0
for f in "$CONF" "$DIR/cgroup.conf"; do
    if ! cmp -s "$f.new" "$f"; then mv "$f.new" "$f"; changed=1; else rm -f "$f.new"; fi
done
echo "export SLURM_CONF=$CONF" >"$DIR/env.sh"
export SLURM_CONF="$CONF"
if (( changed )) && { alive "$DIR/run/slurmctld.pid" || alive "$DIR/run/slurmd.pid"; }; then
    say "configuration changed: restarting the daemons"
    "$(dirname "$0")/slurm-down.sh" "$DIR" >/dev/null
fi

# --- munge ----------------------------------------------------------------
if [[ ! -s "$DIR/munge/munge.key" ]]; then
    # 1 KiB of randomness, the size mungekey creates.
    (umask 077 && head -c 1024 /dev/urandom >"$DIR/munge/munge.key")
fi
chmod 0400 "$DIR/munge/munge.key"
if ! alive "$DIR/run/munged.pid"; then
    say "starting munged"
    rm -f "$SOCKET" "$SOCKET.lock"
    munged --force --key-file="$DIR/munge/munge.key" --socket="$SOCKET" \
        --pid-file="$DIR/run/munged.pid" --log-file="$DIR/log/munged.log" \
        --seed-file="$DIR/munge/munged.seed" \
        || die "munged did not start (log: $DIR/log/munged.log)"
fi
wait_for "$DAEMON_WAIT" bash -c "munge -S '$SOCKET' -n | unmunge -S '$SOCKET'" \
    || die "munged does not answer on $SOCKET (log: $DIR/log/munged.log)"

# --- slurmctld and slurmd -------------------------------------------------
if ! alive "$DIR/run/slurmctld.pid"; then
    say "starting slurmctld on 127.0.0.1:$CTLD_PORT"
    slurmctld -f "$CONF" || die "slurmctld did not start (log: $DIR/log/slurmctld.log)"
fi
wait_for "$DAEMON_WAIT" scontrol ping \
    || die "slurmctld does not answer (log: $DIR/log/slurmctld.log)"
if ! alive "$DIR/run/slurmd.pid"; then
    say "starting slurmd ($NODE, $CPUS CPUs) on 127.0.0.1:$SLURMD_PORT"
    slurmd -f "$CONF" -N "$NODE" || die "slurmd did not start (log: $DIR/log/slurmd.log)"
fi

node_idle() {
    local state
    state="$(sinfo -h -N -n "$NODE" -o %T 2>/dev/null)"
    [[ "$state" == idle* || "$state" == mixed* || "$state" == allocated* ]]
}
if ! wait_for "$IDLE_WAIT" node_idle; then
    # A node left down by an earlier run returns once it is told to.
    scontrol update nodename="$NODE" state=resume >/dev/null 2>&1 || true
    wait_for 10 node_idle || die "node $NODE is not idle after ${IDLE_WAIT}s: $(sinfo -h -N -o '%T %E' 2>&1) \
(logs: $DIR/log/)"
fi
say "node $NODE is up with $CPUS CPUs"
echo "export SLURM_CONF=$CONF"
