#!/usr/bin/env bash
# Renders one `dqpose render` sequence as N frame ranges in parallel processes with GNU parallel
# (Debian: parallel). Frames keep their numbers, and the files are byte for byte those of one
# `dqpose render` run. Extra GNU parallel options (e.g. remote machines sharing the folder:
# PARALLEL='-S host1,host2 --workdir .') come from the PARALLEL environment variable, as always
# with GNU parallel. See docs/farm.md.
set -euo pipefail
frame_ranges_program="render_parallel.sh"
source "$(dirname "${BASH_SOURCE[0]}")/frame_ranges.sh"

usage() {
  cat <<'EOF'
usage: tools/render_parallel.sh [--dqpose PATH] [--jobs J] N RENDER_OPTION...
  N              number of frame ranges (processes), each `dqpose render ... --frames FIRST:LAST`
  RENDER_OPTION  the options of `dqpose render` for the whole sequence (--trajectory FILE
                 --mesh FILE ... -o PATTERN), without --frames
  --jobs J       ranges running at once (default: N)
  --dqpose PATH  the program (default: $DQPOSE, dqpose on the PATH, or this checkout's build)
Add `--threads T` to the render options to give each process T threads (default: all cores).
EOF
}

jobs=""
frame_ranges_options="--jobs"
frame_ranges_option() {
  [[ "$2" =~ ^[1-9][0-9]*$ ]] || frame_ranges_usage_error "--jobs must be a whole number >= 1, got '$2'"
  jobs="$2"
}
frame_ranges_prepare "$@"
command -v parallel >/dev/null || frame_ranges_error "GNU parallel is not installed (Debian: apt-get install parallel)"
mapfile -t ranges < <(frame_ranges "$count" "$tasks")

# -q: the render options reach dqpose as they are (no shell in between). --halt soon,fail=1:
# after a failure start no new range but let the running ones finish (a killed render could
# leave a temporary file). Each range's messages are tagged with its frames.
parallel -q --jobs "${jobs:-$tasks}" --halt soon,fail=1 --tagstring 'frames {}:' \
  "$dqpose" render "${render_options[@]}" --quiet --frames '{}' ::: "${ranges[@]}" ||
  frame_ranges_error "a frame range failed (its messages are above, tagged 'frames FIRST:LAST'); the frames of the ranges that finished are written"
printf '%s: %d frames in %d ranges written\n' "$frame_ranges_program" "$count" "$tasks" >&2
