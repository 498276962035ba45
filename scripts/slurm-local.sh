#!/usr/bin/env bash
# A single-node Slurm on this machine (slurmctld and slurmd on localhost, munge for
# authentication), for tests/it/slurm.rs and for trying scripts/slurm-sweep.sh.
#   scripts/slurm-local.sh start DIR   # writes DIR/slurm.conf, starts munged, slurmctld, slurmd
#   scripts/slurm-local.sh stop DIR    # stops the daemons it started (by their pid files)
# Needs root and Debian's slurm-wlm and munge. Everything it writes is under DIR (config,
# spool, logs, pid files) except munged's socket; /etc/slurm is left alone: clients find the
# cluster through SLURM_CONF=DIR/slurm.conf.
set -euo pipefail
cmd=${1:?usage: slurm-local.sh start|stop DIR}
dir=$(realpath -m "${2:?usage: slurm-local.sh start|stop DIR}")
conf="$dir/slurm.conf"

stop() {
  for d in slurmd slurmctld; do
    if [[ -f "$dir/$d.pid" ]]; then
      kill "$(cat "$dir/$d.pid")" 2>/dev/null || true
      rm -f "$dir/$d.pid"
    fi
  done
}

case "$cmd" in
stop) stop; exit 0 ;;
start) ;;
*) echo "slurm-local.sh: unknown command $cmd" >&2; exit 2 ;;
esac

for t in munged slurmctld slurmd sbatch sinfo; do
  command -v "$t" >/dev/null || { echo "slurm-local.sh: $t not found (apt-get install slurm-wlm munge)" >&2; exit 3; }
done
[[ $(id -u) == 0 ]] || { echo "slurm-local.sh: needs root (slurmd runs jobs as their user)" >&2; exit 3; }
mkdir -p "$dir/spool/ctld" "$dir/spool/d" "$dir/log"
host=$(hostname -s)
cpus=$(nproc)
cat >"$conf" <<CONF
# Written by raps scripts/slurm-local.sh: a single-node cluster for tests.
ClusterName=raps-local
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$dir/spool/ctld
SlurmdSpoolDir=$dir/spool/d
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MpiDefault=none
SlurmctldTimeout=30
SlurmdTimeout=30
NodeName=$host CPUs=$cpus State=UNKNOWN
PartitionName=local Nodes=ALL Default=YES MaxTime=INFINITE State=UP OverSubscribe=FORCE:4
CONF
export SLURM_CONF="$conf"

# munge: one daemon per machine; start it unless one answers.
if ! munge -n </dev/null >/dev/null 2>&1; then
  [[ -s /etc/munge/munge.key ]] || { echo "slurm-local.sh: /etc/munge/munge.key missing" >&2; exit 3; }
  mkdir -p /run/munge && chown munge:munge /run/munge
  runuser -u munge -- /usr/sbin/munged
  for _ in $(seq 50); do munge -n </dev/null >/dev/null 2>&1 && break; sleep 0.1; done
  munge -n </dev/null >/dev/null || { echo "slurm-local.sh: munged does not answer" >&2; exit 4; }
fi

stop
slurmctld -f "$conf"
slurmd -f "$conf"
# Wait until the node takes jobs.
for _ in $(seq 120); do
  state=$(sinfo -h -N -o '%T' 2>/dev/null | head -1 || true)
  [[ $state == idle || $state == mixed ]] && { echo "slurm: node $host $state"; exit 0; }
  sleep 0.5
done
echo "slurm-local.sh: the node did not come up (state '${state:-none}'); logs in $dir/log" >&2
tail -n 20 "$dir/log/slurmctld.log" "$dir/log/slurmd.log" >&2 || true
exit 5
