#!/usr/bin/env bash
# run_readme_walkthrough.sh README BUILD_DIR TESTS_DIR SCRATCH: see tests/docs/CMakeLists.txt.
set -euo pipefail
readme="$1" build="$2" tests="$3" scratch="$4"
if ! command -v gnuplot >/dev/null; then
  echo "gnuplot is not installed (Debian: gnuplot-nox): the walk-through's plot steps cannot run; skipped"
  exit 77
fi
rm -rf "$scratch"
mkdir -p "$scratch"
ln -s "$build" "$scratch/build"
ln -s "$tests" "$scratch/tests"
# The blocks: the ```sh fence right after each marker line, up to its closing fence.
awk '
  /^<!-- walkthrough -->$/ { marked = 1; next }
  marked && /^```sh$/      { inside = 1; marked = 0; blocks++; next }
  inside && /^```$/        { inside = 0; next }
  inside                   { print }
  { marked = 0 }
  END { if (blocks < 6) { print "exit 3  # the README has only " blocks " walkthrough blocks" } }
' "$readme" > "$scratch/walkthrough.sh"
cd "$scratch"
echo "running $(grep -c . walkthrough.sh) lines of the README's walk-through in $scratch"
bash -euo pipefail -x walkthrough.sh
for f in out/slerp.tum out/bspline.tum out/bspline_errors.csv out/fused.tum out/fused_errors.csv \
         out/fuse_report.json out/trajectories.png out/errors.svg out/frames/frame_0000.png out/frames/frame_0030.png; do
  [ -s "$f" ] || { echo "the walk-through did not make $f"; exit 1; }
done
echo "walk-through passed"
