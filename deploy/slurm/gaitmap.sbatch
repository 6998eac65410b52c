#!/usr/bin/env bash
# One gaitmap map build as a Slurm job: the master on the first task, a worker on every other
# task (srun --multi-prog), each task logging to its own file. Before the wall time runs out
# Slurm sends SIGTERM (--signal): the master writes a checkpoint and exits, the workers hand
# their chunks back, and this script requeues the job, which then resumes from the checkpoint.
# A master killed outright before its first checkpoint (a node lost in the first minutes) is
# requeued too, up to GAITMAP_RETRIES times (default 3): `resume` then starts the run again
# from its config.toml.
#
#   sbatch deploy/slurm/gaitmap.sbatch RUN_DIR [gaitmap-master run flags...]
#   sbatch --ntasks=240 --time=48:00:00 deploy/slurm/gaitmap.sbatch runs/20k-1 --preset paper-20k
#
# Environment: GAITMAP_BIN (directory of gaitmap-master and gaitmap-worker; default
# $SLURM_SUBMIT_DIR/target/release, else PATH), GAITMAP_PORT (default 50051), GAITMAP_TOKEN
# (default: a fresh one per job), GAITMAP_LOGS (default RUN_DIR.logs).
#SBATCH --job-name=gaitmap
#SBATCH --ntasks=3
#SBATCH --cpus-per-task=1
#SBATCH --time=48:00:00
#SBATCH --signal=TERM@300
#SBATCH --requeue
#SBATCH --open-mode=append
#SBATCH --output=gaitmap-%j.out
set -euo pipefail

if [ $# -lt 1 ]; then
  echo "usage: sbatch gaitmap.sbatch RUN_DIR [gaitmap-master run flags...]" >&2
  exit 2
fi
run_dir=$1; shift
bin=${GAITMAP_BIN:-${SLURM_SUBMIT_DIR:-.}/target/release}
[ -x "$bin/gaitmap-master" ] || bin=$(dirname "$(command -v gaitmap-master)")
port=${GAITMAP_PORT:-50051}
logs=${GAITMAP_LOGS:-$run_dir.logs}
mkdir -p "$logs"
export GAITMAP_TOKEN=${GAITMAP_TOKEN:-$(head -c 24 /dev/urandom | base64)}
master_host=$(scontrol show hostnames "$SLURM_JOB_NODELIST" | head -n 1)

if [ -f "$run_dir/config.toml" ]; then
  master=("$bin/gaitmap-master" resume "$run_dir" "$@")
  echo "$(date -Is) job $SLURM_JOB_ID (restart ${SLURM_RESTART_COUNT:-0}): resuming $run_dir"
else
  master=("$bin/gaitmap-master" run --out "$run_dir" "$@")
  echo "$(date -Is) job $SLURM_JOB_ID: starting $run_dir"
fi
master+=(--listen "0.0.0.0:$port" --checkpoint-seconds "${GAITMAP_CHECKPOINT_SECONDS:-300}")
worker=("$bin/gaitmap-worker" --master "http://$master_host:$port"
        --threads "${SLURM_CPUS_PER_TASK:-1}" --give-up-after 3600)

tasks=${SLURM_NTASKS:-3}
conf="$logs/multi-prog-$SLURM_JOB_ID.conf"
{
  echo "0 ${master[*]}"
  [ "$tasks" -gt 1 ] && echo "1-$((tasks - 1)) ${worker[*]}"
} > "$conf"

set +e
srun --kill-on-bad-exit=0 --open-mode=append --output="$logs/%j-task%t.log" --multi-prog "$conf"
status=$?
set -e

if [ -f "$run_dir/summary.json" ]; then
  echo "$(date -Is) job $SLURM_JOB_ID: finished"
  exit 0
fi
if ls "$run_dir"/checkpoint-*.bin >/dev/null 2>&1; then
  echo "$(date -Is) job $SLURM_JOB_ID: interrupted (srun status $status); requeueing to resume"
  scontrol requeue "$SLURM_JOB_ID"
  exit 0
fi
if [ -f "$run_dir/config.toml" ] && [ "${SLURM_RESTART_COUNT:-0}" -lt "${GAITMAP_RETRIES:-3}" ]; then
  echo "$(date -Is) job $SLURM_JOB_ID: stopped before its first checkpoint (srun status $status); requeueing to start it again"
  scontrol requeue "$SLURM_JOB_ID"
  exit 0
fi
echo "$(date -Is) job $SLURM_JOB_ID: failed before its first checkpoint (srun status $status); see $logs" >&2
exit 1
