# shellcheck shell=bash
# Splitting one `dqpose render` into frame ranges, shared by tools/render_parallel.sh (GNU parallel)
# and tools/slurm/render_array.sh (a Slurm job array). Sourced, not run. See docs/farm.md.
#
# The frame count comes from `dqpose render ... --count-frames`: the program's own timeline
# (trajectory span, --start, --end, --fps), so a script never disagrees with render about the
# last frame; it also checks every option and reads the trajectory and the mesh before anything
# is started.
#
# The caller sets frame_ranges_program (its name in messages) and defines usage (prints its
# usage) and frame_ranges_option NAME VALUE (takes one of its own options), then calls
# frame_ranges_prepare "$@".

# frame_ranges_usage_error MESSAGE: the message and the caller's usage on stderr, exit 2.
frame_ranges_usage_error() {
  printf '%s: %s\n' "$frame_ranges_program" "$1" >&2
  usage >&2
  exit 2
}

# frame_ranges_error MESSAGE: the message on stderr, exit 1.
frame_ranges_error() {
  printf '%s: error: %s\n' "$frame_ranges_program" "$1" >&2
  exit 1
}

# frame_ranges_prepare [--dqpose PATH] [OPTION VALUE]... [--] N RENDER_OPTION...
# OPTION is one of the words in $frame_ranges_options (each takes a value, also as
# OPTION=VALUE) and goes to frame_ranges_option. Checks the arguments, finds dqpose, counts the
# frames; sets dqpose (absolute path), count, tasks (N, at most count) and render_options.
frame_ranges_prepare() {
  local dqpose_arg="" name
  while [ $# -gt 0 ]; do
    case "$1" in
      -h | --help) usage; exit 0 ;;
      --) shift; break ;;
      --*=*) name="${1%%=*}" ;;
      -*) name="$1" ;;
      *) break ;;
    esac
    [[ " --dqpose $frame_ranges_options " == *" $name "* ]] ||
      frame_ranges_usage_error "unknown option '$1' before N (render options come after N)"
    if [ "$name" = "$1" ]; then
      [ $# -ge 2 ] || frame_ranges_usage_error "$name needs a value"
      set -- "$name=$2" "${@:3}"
    fi
    if [ "$name" = --dqpose ]; then dqpose_arg="${1#*=}"; else frame_ranges_option "$name" "${1#*=}"; fi
    shift
  done
  [ $# -gt 0 ] || frame_ranges_usage_error "missing N"
  [[ "$1" =~ ^[0-9]+$ ]] && [ "$((10#$1))" -ge 1 ] ||
    frame_ranges_usage_error "N (the number of frame ranges) must be a whole number >= 1, got '$1'"
  tasks="$((10#$1))"
  shift
  frame_ranges_check_options "$@"
  render_options=("$@")
  dqpose="$(frame_ranges_find_dqpose "$dqpose_arg")" || exit $?
  count="$(frame_ranges_count "$dqpose" "$@")" || exit $?
  if [ "$tasks" -gt "$count" ]; then
    printf '%s: the sequence has %d frames: %d ranges of one frame instead of %d\n' \
      "$frame_ranges_program" "$count" "$count" "$tasks" >&2
    tasks="$count"
  fi
}

# frame_ranges_find_dqpose [PATH]: the absolute path of the dqpose program: PATH (from --dqpose),
# else $DQPOSE, else `dqpose` on the PATH, else this checkout's build/bin/dqpose.
frame_ranges_find_dqpose() {
  local candidate="${1:-${DQPOSE:-}}"
  if [ -z "$candidate" ]; then
    candidate="$(command -v dqpose || true)"
    [ -n "$candidate" ] || candidate="$(dirname "${BASH_SOURCE[0]}")/../build/bin/dqpose"
  fi
  [ -x "$candidate" ] && [ -f "$candidate" ] ||
    frame_ranges_error "no dqpose program at '$candidate' (build it with tools/dev.sh build, or pass --dqpose PATH)"
  realpath "$candidate"
}

# frame_ranges_check_options RENDER_OPTION...: the ranges are the script's to choose.
frame_ranges_check_options() {
  [ $# -gt 0 ] || frame_ranges_usage_error "no render options (--trajectory FILE --mesh FILE ... -o PATTERN)"
  local option
  for option in "$@"; do
    case "$option" in
      --frames | --frames=* | --count-frames | --count-frames=*)
        frame_ranges_usage_error "'$option': this script chooses the N frame ranges itself; give the options of the whole sequence" ;;
    esac
  done
}

# frame_ranges_count DQPOSE RENDER_OPTION...: prints the number of frames of the sequence;
# on a bad option or input, dqpose's own message and exit code.
frame_ranges_count() {
  local dqpose="$1" count status=0
  shift
  count="$("$dqpose" render "$@" --count-frames)" || status=$?
  [ "$status" -eq 0 ] || exit "$status"
  [[ "$count" =~ ^[0-9]+$ ]] && [ "$count" -ge 1 ] || frame_ranges_error "dqpose render --count-frames printed '$count'"
  printf '%s\n' "$count"
}

# frame_ranges COUNT N: N contiguous inclusive ranges FIRST:LAST covering frames 0..COUNT-1, one
# a line, their sizes differing by at most one frame (N <= COUNT).
frame_ranges() {
  local count="$1" n="$2" i
  for ((i = 0; i < n; ++i)); do
    printf '%d:%d\n' "$((i * count / n))" "$(((i + 1) * count / n - 1))"
  done
}
