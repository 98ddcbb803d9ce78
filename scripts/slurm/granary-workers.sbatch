#!/bin/bash
# Granary workers as a Slurm job array: each array task runs one granary-worker on a compute
# node, which takes jobs of one study from a granary-server over HTTP until none is left.
#
# `granary slurm submit STUDY_ID [--workers N] [--partition P] [--time T] [--cpus-per-task C]`
# submits this script (it carries a copy) with the right options and environment. By hand:
#
#   export GRANARY_SERVER=http://login1:8080 GRANARY_TOKEN=... GRANARY_STUDY_ID=3
#   sbatch --array=1-8 --cpus-per-task=2 --export=ALL scripts/slurm/granary-workers.sbatch
#
# Environment, exported to the job by sbatch (--export). The token is never put on a command
# line, where `ps` on the node would show it; granary-worker reads it from GRANARY_TOKEN.
#   GRANARY_SERVER     the server's URL as the compute nodes reach it (required)
#   GRANARY_TOKEN      the server's bearer token (required)
#   GRANARY_STUDY_ID   the study whose jobs to run (default 0: any study)
#   GRANARY_WORKER     the granary-worker program (default: granary-worker on PATH)
#   GRANARY_CHECKPOINT_EVERY_S   wall seconds between checkpoints (default 300)
#
# Preemption, scancel and time limits: Slurm sends SIGTERM, then SIGKILL KillWait seconds later
# (slurm.conf, 30 s by default). `exec` below makes granary-worker the batch step's process
# itself, so the SIGTERM reaches it: it checkpoints the running job, uploads the checkpoint to
# the server, releases the job and exits 0 (in well under a second for a small case, a few seconds
# for a thesis-scale one); another array task, on any node, downloads the checkpoint and resumes
# the job, bit-identical to a run that never stopped. --signal=B:TERM@120 asks for that SIGTERM
# 120 s before the time limit, so a job is checkpointed rather than killed at the limit.
#
#SBATCH --job-name=granary-workers
#SBATCH --output=granary-worker-%A_%a.log
#SBATCH --signal=B:TERM@120
#SBATCH --ntasks=1

set -euo pipefail
: "${GRANARY_SERVER:?set GRANARY_SERVER to the granary-server URL the compute nodes reach}"
: "${GRANARY_TOKEN:?set GRANARY_TOKEN and export it to the job (sbatch --export)}"

# Checkpoints are scratch on the node: the server keeps the one that matters.
scratch="${TMPDIR:-/tmp}/granary-worker-${SLURM_JOB_ID:-$$}"
mkdir -p "$scratch"

exec "${GRANARY_WORKER:-granary-worker}" --server "$GRANARY_SERVER" --once \
    --study "${GRANARY_STUDY_ID:-0}" \
    --checkpoint-dir "$scratch" \
    --checkpoint-every "${GRANARY_CHECKPOINT_EVERY_S:-300}"
