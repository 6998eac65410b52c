#!/usr/bin/env bash
# Starts a one-node Slurm cluster on localhost (Debian's packages, no systemd), for trying the
# batch scripts and for CI. Run as root. Idempotent: a cluster already up is left alone.
#   deploy/slurm/local-cluster.sh          # install if needed, configure, start, wait for idle
set -euo pipefail

if sinfo -h -o %T 2>/dev/null | grep -q idle; then
  echo "slurm: already up"; exit 0
fi
if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurmctld slurmd slurm-client munge >/dev/null
fi

# munge: its key and directories belong to the munge user.
for d in /run/munge /var/log/munge /var/lib/munge /etc/munge; do
  mkdir -p "$d"; chown munge:munge "$d"
done
chmod 0700 /etc/munge /var/log/munge /var/lib/munge; chmod 0755 /run/munge
if [ ! -s /etc/munge/munge.key ]; then
  dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
fi
chown munge:munge /etc/munge/munge.key; chmod 0400 /etc/munge/munge.key
pgrep -x munged >/dev/null || su -s /bin/sh munge -c /usr/sbin/munged

# One node at 127.0.0.1 with four CPU slots (a master and workers may share a small machine).
mkdir -p /etc/slurm /var/spool/slurmctld /var/spool/slurmd /var/log/slurm
chown slurm:slurm /var/spool/slurmctld /var/log/slurm
cat > /etc/slurm/slurm.conf <<CONF
ClusterName=gaitmap-local
SlurmctldHost=localhost(127.0.0.1)
SlurmUser=slurm
AuthType=auth/munge
# Job credentials last 10 s instead of 120: a requeued job may start again after that long
# (Slurm holds it back until the old credential has expired).
AuthInfo=cred_expire=10
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
JobRequeue=1
SlurmdParameters=config_overrides
StateSaveLocation=/var/spool/slurmctld
SlurmdSpoolDir=/var/spool/slurmd
SlurmctldPidFile=/run/slurmctld.pid
SlurmdPidFile=/run/slurmd.pid
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
NodeName=localhost NodeAddr=127.0.0.1 CPUs=4 State=UNKNOWN
PartitionName=local Nodes=localhost Default=YES MaxTime=INFINITE State=UP
CONF
# Both start from a clean state (-c): a throwaway cluster has nothing to recover, and jobs
# recovered from a controller that was killed mid-run (a CI machine reused) would hold the node
# in state "mix" until slurmd's next registration notices they are gone.
pgrep -x slurmctld >/dev/null || /usr/sbin/slurmctld -c
pgrep -x slurmd >/dev/null || /usr/sbin/slurmd -c -N localhost

for _ in $(seq 1 60); do
  if sinfo -h -o %T 2>/dev/null | grep -q idle; then
    sinfo; exit 0
  fi
  sleep 1
done
echo "slurm did not come up; see /var/log/slurm/" >&2
sinfo >&2 || true
exit 1
