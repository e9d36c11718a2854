#!/usr/bin/env bash
# Stops the daemons scripts/slurm-up.sh started from DIR (default /tmp/dexspace-slurm),
# by the process ids in their pid files. Always safe to call: daemons that are not
# running, or a DIR that does not exist, are not errors. Leaves DIR in place
# (logs stay readable); pass --purge as a second argument to delete it too.
set -uo pipefail

DIR="${1:-/tmp/dexspace-slurm}"
PURGE="${2:-}"
STOP_WAIT=15   # seconds per daemon before SIGKILL

# Stops the process named in pid file $1: SIGTERM, bounded wait, then SIGKILL.
stop() {
    local file=$1 pid
    [[ -s "$file" ]] || return 0
    pid="$(cat "$file")"
    # Only a live process of the expected name: a recycled pid is left alone.
    if [[ "$pid" =~ ^[0-9]+$ ]] && [[ "$(cat "/proc/$pid/comm" 2>/dev/null)" == "$(basename "$file" .pid)" ]]; then
        kill -TERM "$pid" 2>/dev/null
        local start=$SECONDS
        while kill -0 "$pid" 2>/dev/null; do
            if (( SECONDS - start >= STOP_WAIT )); then kill -KILL "$pid" 2>/dev/null; break; fi
            sleep 0.2
        done
        echo "slurm-down: stopped $(basename "$file" .pid) ($pid)" >&2
    fi
    rm -f "$file"
}

if [[ -d "$DIR/run" ]]; then
    # slurmd first: it may be running jobs that slurmctld tracks.
    stop "$DIR/run/slurmd.pid"
    stop "$DIR/run/slurmctld.pid"
    stop "$DIR/run/munged.pid"
fi
if [[ "$PURGE" == "--purge" && -f "$DIR/slurm.conf" ]]; then
    rm -rf "$DIR"
fi
exit 0
