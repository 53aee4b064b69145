#!/usr/bin/env bash
# run_render_parallel_test.sh DQPOSE SOURCE_DIR: tools/render_parallel.sh (GNU parallel) splits
# a sequence into 3, and unevenly into 5, frame ranges, and the frames are byte for byte those of
# one `dqpose render` run; more ranges than frames give one frame each; bad arguments and a
# range that fails give clear errors. GNU parallel keeps its files in the temporary folder
# (PARALLEL_HOME), never in ~/.parallel (HOME names a folder that must stay unmade). Exit 77 (skipped) without GNU parallel.
set -euo pipefail
dqpose="$1" source_dir="$2"
data="$source_dir/tests/data"
script="$source_dir/tools/render_parallel.sh"
source "$(dirname "${BASH_SOURCE[0]}")/test_sequence.sh"
command -v parallel >/dev/null || { echo "skipped: GNU parallel is not installed (Debian: parallel)"; exit 77; }
tmp="$(mktemp -d "${TMPDIR:-/tmp}/dqpose-parallel.XXXXXX")"
trap 'rm -rf "$tmp"' EXIT
# GNU parallel's files go to PARALLEL_HOME; HOME names a folder that must stay unmade.
export PARALLEL_HOME="$tmp/parallel-home" HOME="$tmp/home" DQPOSE="$dqpose"
fail() { echo "FAILED: $*"; exit 1; }

# The frame count the scripts split is the number of frames one run writes.
count="$("$dqpose" render "${render_options[@]}" --count-frames -o "$tmp/single/frame_%03d.png")"
[ ! -e "$tmp/single" ] || fail "--count-frames wrote $tmp/single"
"$dqpose" render "${render_options[@]}" --quiet -o "$tmp/single/frame_%03d.png"
[ "$count" -eq "$sequence_frames" ] && [ "$(ls "$tmp/single" | wc -l)" -eq "$count" ] ||
  fail "--count-frames says $count, the single run wrote $(ls "$tmp/single" | wc -l) frames, expected $sequence_frames"

# check_split N [SCRIPT_OPTION...]: N ranges make the single run's frames.
check_split() {
  local n="$1" out="$tmp/split$1"
  shift
  "$script" "$@" "$n" "${render_options[@]}" -o "$out/frame_%03d.png" 2>"$tmp/err" ||
    fail "render_parallel.sh $* $n: $(cat "$tmp/err")"
  grep -qF "$sequence_frames frames in $n ranges written" "$tmp/err" || fail "render_parallel.sh $* $n said: $(cat "$tmp/err")"
  same_frames "$tmp/single" "$out" || fail "$n ranges: not the frames of the single run"
  echo "$n ranges${*:+ ($*)}: byte-identical to one run"
}
check_split 3
check_split 5 --jobs 2
[ ! -e "$HOME" ] || fail "something wrote to HOME ($HOME)"

# More ranges than frames: 3 frames (t = 12, 12.1, 12.2) as 3 one-frame ranges.
"$script" 7 "${render_options[@]/13.1/12.2}" -o "$tmp/short/frame_%03d.png" 2>"$tmp/err"
grep -qF "has 3 frames: 3 ranges of one frame instead of 7" "$tmp/err" || fail "no note of the clamp: $(cat "$tmp/err")"
[ "$(cd "$tmp/short" && ls | tr '\n' ' ')" = "frame_000.png frame_001.png frame_002.png " ] ||
  fail "3 one-frame ranges wrote $(ls "$tmp/short")"
cmp "$tmp/single/frame_002.png" "$tmp/short/frame_002.png" || fail "frame 2 differs from the single run's"

# refuses EXIT_CODE MESSAGE ARG...: render_parallel.sh ARG... exits EXIT_CODE with MESSAGE.
refuses() {
  local code="$1" message="$2" status=0
  shift 2
  "$script" "$@" >"$tmp/out" 2>"$tmp/err" || status=$?
  [ "$status" -eq "$code" ] || fail "render_parallel.sh $* exited $status, not $code: $(cat "$tmp/err")"
  grep -qF -- "$message" "$tmp/err" || fail "render_parallel.sh $*: no '$message' in: $(cat "$tmp/err")"
  echo "refused ($code): $(grep -F -- "$message" "$tmp/err" | head -n 1)"
}
o=(-o "$tmp/bad/frame_%03d.png")
refuses 2 "got 'x'" x "${render_options[@]}" "${o[@]}"
refuses 2 "--jobs must be a whole number >= 1, got '0'" --jobs 0 3 "${render_options[@]}" "${o[@]}"
refuses 2 "'--frames=2:': this script chooses the N frame ranges itself" 3 "${render_options[@]}" --frames=2: "${o[@]}"
refuses 1 "$tmp/missing.obj: no such file" 3 "${render_options[@]/$data\/meshes\/spot.obj/$tmp/missing.obj}" "${o[@]}"
[ ! -e "$tmp/bad" ] || fail "a refused split wrote $tmp/bad"
# Ranges that fail while rendering (the output folder cannot be made: a file is in its place).
: >"$tmp/file"
refuses 1 "a frame range failed" 3 "${render_options[@]}" -o "$tmp/file/frame_%03d.png"
grep -q "^frames 0:3:.*$tmp/file" "$tmp/err" || fail "the failing range's message is not tagged with its frames: $(cat "$tmp/err")"
echo "render_parallel.sh: splits byte-identical to one run, refusals clear"
