#!/bin/bash
# A dataset fitted by a Slurm job array: each task fits its shard of the inputs (a stable hash of
# each relative path, so the tasks agree without talking) into the same output directory.
#
#   sbatch --array=0-99 examples/slurm/batch.sbatch IN_DIR OUT_DIR [keyfit batch options]
#   sbatch --dependency=afterany:JOBID --wrap "keyfit batch --merge OUT_DIR"   # then merge
#
# A task killed or preempted can be run again (scontrol requeue, or the same sbatch): it skips
# what its shard's manifest says is done. KEYFIT names the keyfit command (default: keyfit on
# PATH); OUT_DIR must be on a file system every node sees.
#SBATCH --job-name=keyfit-batch
#SBATCH --cpus-per-task=1
#SBATCH --output=keyfit-batch-%A_%a.log
set -euo pipefail
if [ $# -lt 2 ]; then
  echo "usage: sbatch --array=0-N batch.sbatch IN_DIR OUT_DIR [keyfit batch options]" >&2
  exit 2
fi
in=$1
out=$2
shift 2
exec "${KEYFIT:-keyfit}" batch "$in" -o "$out" \
  --shard "${SLURM_ARRAY_TASK_ID:?not in a job array}/${SLURM_ARRAY_TASK_COUNT:?not in a job array}" \
  --jobs "${SLURM_CPUS_PER_TASK:-1}" -q "$@"
