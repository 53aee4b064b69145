# shellcheck shell=bash
# The sequence the farm tests split (sourced; needs $data = tests/data): 12 frames of Spot along
# seconds 12..13.1 of the bundled recording at 10 fps, 160x120, with its path drawn.
render_options=(--trajectory "$data/mocap2gt/real/mocap_data.txt" --mesh "$data/meshes/spot.obj" --scale 0.15
  --size 160x120 --fov 40 --look-at=-1.2,-0.85,1.4,-1.43,0.65,0.76,0,0,1 --start 12 --end 13.1 --fps 10
  --draw-trajectory --background 1,1,1)
sequence_frames=12

# same_frames DIR_A DIR_B: both folders hold the same frame files (frame_*), byte for byte, and
# they show motion (the first and last frames differ).
same_frames() {
  local a="$1" b="$2" f
  ! cmp -s "$a/frame_000.png" "$a/frame_$(printf %03d $((sequence_frames - 1))).png" ||
    { echo "FAILED: the first and last frames in $a are the same"; return 1; }
  diff <(cd "$a" && ls frame_*) <(cd "$b" && ls frame_*) || { echo "FAILED: $b holds other frames than $a (diff above)"; return 1; }
  for f in "$a"/frame_*; do
    cmp "$f" "$b/${f##*/}" || { echo "FAILED: ${f##*/} differs between $a and $b"; return 1; }
  done
}
