#!/usr/bin/env bash
# run_render_array_script_test.sh DQPOSE SOURCE_DIR: tools/slurm/render_array.sh without a
# cluster. A stand-in `sbatch` first on the PATH records what it is given (options and the batch
# script on stdin); the test checks the refusals of bad arguments and input (exit code, message,
# and that nothing was submitted), the sbatch command line, and runs the recorded batch script
# once per array task, as Slurm would, against one `dqpose render` run. The real scheduler is
# tested by cluster.slurm_array.
set -euo pipefail
dqpose="$1" source_dir="$2"
data="$source_dir/tests/data"
script="$source_dir/tools/slurm/render_array.sh"
source "$(dirname "${BASH_SOURCE[0]}")/test_sequence.sh"
tmp="$(mktemp -d "${TMPDIR:-/tmp}/dqpose-array-script.XXXXXX")"
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAILED: $*"; exit 1; }

mkdir -p "$tmp/bin" "$tmp/single" "$tmp/array"
cat >"$tmp/bin/sbatch" <<'EOF'
#!/usr/bin/env bash
# Stand-in sbatch: records its arguments and stdin; FAKE_SBATCH=refuse fails like sbatch does.
printf '%s\n' "$@" >"$FAKE_SBATCH_DIR/args"
cat >"$FAKE_SBATCH_DIR/job.sh"
if [ "${FAKE_SBATCH:-}" = refuse ]; then
  echo "sbatch: error: Batch job submission failed: Invalid partition name specified" >&2
  exit 1
fi
echo "4242;testcluster"
EOF
chmod +x "$tmp/bin/sbatch"
export FAKE_SBATCH_DIR="$tmp" PATH="$tmp/bin:$PATH"

# refuses EXIT_CODE MESSAGE ARG...: render_array.sh ARG... exits EXIT_CODE, says MESSAGE on
# stderr, prints nothing on stdout and does not call sbatch.
refuses() {
  local code="$1" message="$2" status=0
  shift 2
  rm -f "$tmp/args"
  (cd "$tmp/array" && PATH="${script_path:-$PATH}" "$script" "$@") >"$tmp/out" 2>"$tmp/err" || status=$?
  [ "$status" -eq "$code" ] || fail "render_array.sh $* exited $status, not $code: $(cat "$tmp/err")"
  grep -qF -- "$message" "$tmp/err" || fail "render_array.sh $*: no '$message' in: $(cat "$tmp/err")"
  [ ! -s "$tmp/out" ] || fail "render_array.sh $* printed on stdout: $(cat "$tmp/out")"
  [ ! -e "$tmp/args" ] || fail "render_array.sh $* called sbatch"
  echo "refused ($code): $(head -n 1 "$tmp/err")"
}
o=(-o "$tmp/array/frame_%03d.png")
d=(--dqpose "$dqpose")
refuses 2 "missing N" "${d[@]}"
refuses 2 "got '0'" "${d[@]}" 0 "${render_options[@]}" "${o[@]}"
refuses 2 "got 'three'" "${d[@]}" three "${render_options[@]}" "${o[@]}"
refuses 2 "got '-3'" "${d[@]}" -- -3 "${render_options[@]}" "${o[@]}"
refuses 2 "unknown option '--tasks'" "${d[@]}" --tasks 3 "${render_options[@]}" "${o[@]}"
refuses 2 "no render options" "${d[@]}" 3
refuses 2 "'--frames': this script chooses the N frame ranges itself" "${d[@]}" 3 "${render_options[@]}" --frames 0:3 "${o[@]}"
refuses 2 "'--count-frames': this script chooses" "${d[@]}" 3 "${render_options[@]}" --count-frames "${o[@]}"
refuses 2 "--sbatch needs a value" "${d[@]}" --sbatch
refuses 1 "no dqpose program at '$tmp/none'" --dqpose "$tmp/none" 3 "${render_options[@]}" "${o[@]}"
# dqpose's own messages, from `dqpose render --count-frames` on this machine.
refuses 1 "$tmp/missing.tum" "${d[@]}" 3 "${render_options[@]/$data\/mocap2gt\/real\/mocap_data.txt/$tmp/missing.tum}" "${o[@]}"
printf '0 0 0 0 0 0 0 1\n1 0 0 0 0 0 0 1\nnot a pose\n' >"$tmp/bad.tum"
refuses 1 "$tmp/bad.tum:3" "${d[@]}" 3 --trajectory "$tmp/bad.tum" --mesh "$data/meshes/spot.obj" --size 16x12 --fov 40 \
  --camera 0,0,-3,0,0,0,1 "${o[@]}"
refuses 1 "$tmp/missing.obj" "${d[@]}" 3 "${render_options[@]/$data\/meshes\/spot.obj/$tmp/missing.obj}" "${o[@]}"
refuses 1 "--end 11 is before --start 12" "${d[@]}" 3 "${render_options[@]/13.1/11}" "${o[@]}"
refuses 2 "--size" "${d[@]}" 3 "${render_options[@]/160x120/160}" "${o[@]}"
refuses 2 "The following argument was not expected: --bogus" "${d[@]}" 3 "${render_options[@]}" --bogus "${o[@]}"
# No sbatch on the PATH (only the tools the script needs before it looks for sbatch).
mkdir -p "$tmp/nobin"
for tool in bash dirname realpath head tr; do ln -s "$(command -v "$tool")" "$tmp/nobin/$tool"; done
script_path="$tmp/nobin" refuses 1 "sbatch is not installed" "${d[@]}" 3 "${render_options[@]}" "${o[@]}"
# sbatch's own refusal.
status=0
(cd "$tmp/array" && FAKE_SBATCH=refuse "$script" "${d[@]}" 3 "${render_options[@]}" "${o[@]}") >"$tmp/out" 2>"$tmp/err" || status=$?
[ "$status" -eq 1 ] && grep -q "Invalid partition" "$tmp/err" && grep -q "sbatch refused the job array" "$tmp/err" ||
  fail "sbatch's refusal: exit $status, $(cat "$tmp/err")"
[ ! -s "$tmp/out" ] || fail "printed a job id although sbatch refused: $(cat "$tmp/out")"

# A submission of 5 ranges: the job id on stdout, the array and the caller's sbatch options.
job_id="$(cd "$tmp/array" && "$script" "${d[@]}" --sbatch --partition=render --sbatch=--time=5 5 "${render_options[@]}" "${o[@]}")"
[ "$job_id" = 4242 ] || fail "printed '$job_id', not the job id 4242"
for arg in --parsable --array=0-4 "--chdir=$tmp/array" --job-name=dqpose-render --partition=render --time=5; do
  grep -qxF -- "$arg" "$tmp/args" || fail "sbatch was not given $arg: $(tr '\n' ' ' <"$tmp/args")"
done
# Each array task runs the batch script as Slurm would; together they make the single run's frames.
"$dqpose" render "${render_options[@]}" --quiet -o "$tmp/single/frame_%03d.png"
[ "$(ls "$tmp/single" | wc -l)" -eq "$sequence_frames" ] || fail "the single run wrote $(ls "$tmp/single" | wc -l) frames"
ranges=""
for task in 0 1 2 3 4; do
  ranges+="$( (cd "$tmp/array" && SLURM_ARRAY_TASK_ID=$task bash "$tmp/job.sh") | sed -n 's/.*: frames //p') "
done
[ "$ranges" = "0:1 2:3 4:6 7:8 9:11 " ] || fail "the 5 tasks rendered the ranges '$ranges', not 0:1 2:3 4:6 7:8 9:11"
same_frames "$tmp/single" "$tmp/array" || fail "the array tasks' frames are not those of the single run"

# More tasks than frames: one frame each, said on stderr.
(cd "$tmp/array" && "$script" "${d[@]}" 40 "${render_options[@]}" "${o[@]}") >"$tmp/out" 2>"$tmp/err"
grep -q "has $sequence_frames frames: $sequence_frames ranges of one frame instead of 40" "$tmp/err" || fail "no note of the clamp: $(cat "$tmp/err")"
grep -qxF -- "--array=0-$((sequence_frames - 1))" "$tmp/args" || fail "40 tasks for $sequence_frames frames: $(tr '\n' ' ' <"$tmp/args")"
grep -qF "ranges=(0:0 1:1 2:2 " "$tmp/job.sh" || fail "one frame per task expected: $(grep ranges= "$tmp/job.sh")"
echo "render_array.sh: refusals, the sbatch command and 5 recorded array tasks byte-identical to one run"
