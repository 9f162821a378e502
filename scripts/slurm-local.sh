#!/usr/bin/env bash
# A single-node SLURM cluster on localhost, for trying `bubbly sweep slurm` on one machine or in a
# container without systemd (needs Debian's slurm-wlm and munge; run as root).
#   scripts/slurm-local.sh start   # munged with a fresh key, slurmctld and slurmd in the background
#   scripts/slurm-local.sh stop
# While it runs, `export SLURM_CONF=/tmp/bubbly-slurm/slurm.conf` points sbatch/squeue at it.
set -euo pipefail
dir=/tmp/bubbly-slurm
conf=$dir/slurm.conf
case "${1:-}" in
start)
  mkdir -p "$dir"/{state,spool,log} /run/munge /var/log/munge /var/lib/munge /etc/munge
  chown -R munge:munge /run/munge /var/log/munge /var/lib/munge /etc/munge 2>/dev/null || true
  if [ ! -s /etc/munge/munge.key ]; then
    dd if=/dev/urandom bs=1 count=1024 of=/etc/munge/munge.key status=none
    chown munge:munge /etc/munge/munge.key 2>/dev/null || true
    chmod 400 /etc/munge/munge.key
  fi
  # munged: started unless one answers, then waited for (its socket appears a moment later).
  if ! munge -n >/dev/null 2>&1; then
    runuser -u munge -- munged --force 2>/dev/null || munged --force
  fi
  for _ in $(seq 50); do
    munge -n >/dev/null 2>&1 && break
    sleep 0.2
  done
  munge -n >/dev/null || { echo "slurm-local: munged does not answer" >&2; exit 1; }
  cpus=$(nproc)
  mem=$(awk '/MemTotal/ {print int($2 / 1024 * 0.8)}' /proc/meminfo)
  cat > "$conf" <<CONF
ClusterName=bubbly
SlurmctldHost=localhost
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
MpiDefault=none
ReturnToService=2
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/backfill
NodeName=localhost CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP
CONF
  export SLURM_CONF=$conf
  slurmctld -D -f "$conf" >"$dir/log/slurmctld.out" 2>&1 &
  echo $! > "$dir/slurmctld.bg"
  slurmd -D -f "$conf" >"$dir/log/slurmd.out" 2>&1 &
  echo $! > "$dir/slurmd.bg"
  for _ in $(seq 60); do
    if sinfo -h -o %T 2>/dev/null | grep -qE '^(idle|mixed|allocated)'; then
      echo "slurm-local: up ($cpus CPUs); export SLURM_CONF=$conf"
      exit 0
    fi
    sleep 1
  done
  echo "slurm-local: the node did not come up; logs in $dir/log" >&2
  tail -n 20 "$dir"/log/*.log >&2 || true
  exit 1
  ;;
stop)
  for d in slurmd slurmctld; do
    [ -f "$dir/$d.bg" ] && kill "$(cat "$dir/$d.bg")" 2>/dev/null || true
  done
  pkill -x slurmd 2>/dev/null || true
  pkill -x slurmctld 2>/dev/null || true
  # Wait for the daemons to go before munged, so a quick restart finds nothing half-stopped.
  for _ in $(seq 50); do
    pgrep -x slurmd >/dev/null || pgrep -x slurmctld >/dev/null || break
    sleep 0.2
  done
  pkill -x munged 2>/dev/null || true
  for _ in $(seq 50); do
    pgrep -x munged >/dev/null || break
    sleep 0.2
  done
  rm -rf "$dir/state" "$dir/spool"
  echo "slurm-local: stopped"
  ;;
*)
  echo "usage: $0 start|stop" >&2
  exit 2
  ;;
esac
