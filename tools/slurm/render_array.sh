#!/usr/bin/env bash
# Submits one `dqpose render` sequence to Slurm as a job array of N frame ranges: array task i
# runs `dqpose render ... --frames FIRST_i:LAST_i`. Frames keep their numbers, and the files are
# byte for byte those of one `dqpose render` run. Prints the job id on stdout. See docs/farm.md.
#
# Everything is checked on the submitting machine first (`dqpose render --count-frames` reads the
# trajectory and the model), so bad input is an error here, not N failed tasks. The tasks run in
# the current folder with the same dqpose program (both must be reachable from the compute
# nodes, e.g. a shared file system); each task's output goes to slurm-JOBID_TASK.out unless an
# --sbatch option says otherwise. Other sbatch settings can also come from SBATCH_* variables.
set -euo pipefail
frame_ranges_program="render_array.sh"
source "$(dirname "${BASH_SOURCE[0]}")/../frame_ranges.sh"

usage() {
  cat <<'EOF'
usage: tools/slurm/render_array.sh [--dqpose PATH] [--sbatch ARG]... N RENDER_OPTION...
  N              number of array tasks, each rendering one frame range
  RENDER_OPTION  the options of `dqpose render` for the whole sequence (--trajectory FILE
                 --mesh FILE ... -o PATTERN), without --frames
  --sbatch ARG   one more sbatch option, e.g. --sbatch --partition=render --sbatch --time=30
                 (repeatable; defaults: --job-name=dqpose-render)
  --dqpose PATH  the program (default: $DQPOSE, dqpose on the PATH, or this checkout's build)
EOF
}

sbatch_args=(--job-name=dqpose-render)
frame_ranges_options="--sbatch"
frame_ranges_option() { sbatch_args+=("$2"); }
frame_ranges_prepare "$@"
command -v sbatch >/dev/null || frame_ranges_error "sbatch is not installed (Debian: slurm-client) or not on the PATH"

# The batch script carries the ranges and the command, every word quoted: task i picks range i.
# (`scontrol write batch_script JOBID` shows it.)
job_script="$(
  printf '#!/bin/bash\n'
  printf '# dqpose render, %d frames in %d ranges (tools/slurm/render_array.sh)\n' "$count" "$tasks"
  printf 'set -eu\n'
  printf 'ranges=(%s)\n' "$(frame_ranges "$count" "$tasks" | tr '\n' ' ')"
  printf 'range="${ranges[$SLURM_ARRAY_TASK_ID]}"\n'
  printf 'echo "task $SLURM_ARRAY_TASK_ID on $(hostname): frames $range"\n'
  printf 'exec'
  printf ' %q' "$dqpose" render "${render_options[@]}"
  printf ' --quiet --frames "$range"\n'
)"

submitted="$(sbatch --parsable --array="0-$((tasks - 1))" --chdir="$PWD" "${sbatch_args[@]}" <<<"$job_script")" ||
  frame_ranges_error "sbatch refused the job array (its message is above)"
job_id="${submitted%%;*}"  # --parsable prints JOBID or JOBID;CLUSTER
printf '%s: %d frames in %d array tasks, job %s\n' "$frame_ranges_program" "$count" "$tasks" "$job_id" >&2
printf '%s\n' "$job_id"
