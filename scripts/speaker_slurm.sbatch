#!/usr/bin/env bash
# A speaker plan's per-clip jobs as a Slurm job array: task i runs line i of JOBS_DIR/jobs.txt.
#   lipmotion speaker plan RECORDINGS/ -o /shared/jobs/          (a folder every node sees)
#   sbatch --array=1-$(wc -l < /shared/jobs/jobs.txt) scripts/speaker_slurm.sbatch /shared/jobs/
#   # when the array has finished (sbatch --dependency=afterok:ARRAY_JOB_ID for a follow-up job):
#   lipmotion speaker build --from /shared/jobs/ -o SPEAKER_DIR
# Each task aligns and tracks one clip on one core; a task run again after a failure redoes only
# its own clip. lipmotion must be on the nodes' PATH at the path jobs.txt names.
#SBATCH --job-name=lipmotion-clip
#SBATCH --cpus-per-task=1
#SBATCH --mem=2G
#SBATCH --time=00:30:00
#SBATCH --output=lipmotion-clip-%A_%a.log
set -euo pipefail
jobs_dir=${1:?usage: sbatch --array=1-N scripts/speaker_slurm.sbatch JOBS_DIR}
line=$(sed -n "${SLURM_ARRAY_TASK_ID:?run this with sbatch --array}p" "$jobs_dir/jobs.txt")
[ -n "$line" ] || { echo "no line ${SLURM_ARRAY_TASK_ID} in $jobs_dir/jobs.txt" >&2; exit 1; }
eval "$line"
