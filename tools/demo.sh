#!/usr/bin/env bash
# The main job on bundled real data (tests/data/mocap2gt/real, MoCap2GT, Apache-2.0):
#  1. thin the 300 Hz motion capture (seconds 10..40) to 30 Hz keyframes;
#  2. resample them back to the 270 held-out rows of every second with SLERP and with the
#     interpolating B-spline, and evaluate against the held-out 300 Hz reference;
#  3. fuse the 30 Hz keyframes with the real IMU (the authors' extrinsic and time offset) and
#     evaluate the same way;
#  4. plot raw vs interpolated vs fused (2 s window) and the errors over time (dqpose plot);
#  5. render the "spot" mesh moving along 4 s of the fused trajectory (the whole window in view,
#     on a grid floor with shadows), a contact sheet of the frames (OpenImageIO's oiiotool) and,
#     when ffmpeg is installed, a chase-camera video (dqpose render -o demo.mp4).
#   tools/demo.sh BUILD/bin/dqpose OUT_DIR
set -euo pipefail
DQPOSE="$1"
OUT="$2"
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
DATA="$ROOT/tests/data/mocap2gt/real"
mkdir -p "$OUT"
step() { printf '\n== %s\n' "$*" >&2; }

# Keyframes: every 10th row (30 Hz) of seconds 10..40. Reference: the other 9 of every 10 rows,
# strictly inside the keyframes' span.
awk '$1 >= 10 && $1 <= 40' "$DATA/mocap_data.txt" | awk 'NR % 10 == 1' > "$OUT/mocap_30hz.tum"
awk '$1 >= 10 && $1 <= 40' "$DATA/mocap_data.txt" | awk 'NR % 10 != 1' > "$OUT/held_out_300hz.tum"
last="$(tail -n 1 "$OUT/mocap_30hz.tum" | cut -d' ' -f1)"
awk -v last="$last" '$1 < last' "$OUT/held_out_300hz.tum" > "$OUT/reference.tum"

for m in slerp bspline; do
  step "interp --method $m: 30 Hz keyframes -> held-out 300 Hz rows"
  "$DQPOSE" interp "$OUT/mocap_30hz.tum" --at "$OUT/reference.tum" --method "$m" -o "$OUT/interp_$m.tum"
  "$DQPOSE" eval --ref "$OUT/reference.tum" --est "$OUT/interp_$m.tum" --errors "$OUT/errors_interp_$m.csv"
done

step "fuse: 30 Hz keyframes + the real IMU (authors' extrinsic and time offset)"
"$DQPOSE" fuse --poses "$OUT/mocap_30hz.tum" --imu "$DATA/imu_data.txt" \
  --extrinsic=-0.007117477,0.044528666,-0.048920956,0.579779597,-0.415983546,0.445214733,-0.540922499 \
  --time-offset 1034771.506637179 --at "$OUT/reference.tum" --report "$OUT/fuse_report.json" \
  -o "$OUT/fused.tum"
"$DQPOSE" eval --ref "$OUT/reference.tum" --est "$OUT/fused.tum" --errors "$OUT/errors_fused.csv"

step "plot: raw 30 Hz keyframes vs SLERP vs B-spline vs fused, against the held-out rows (seconds 31..33)"
"$DQPOSE" plot "$OUT/interp_slerp.tum" "$OUT/interp_bspline.tum" "$OUT/fused.tum" --raw "$OUT/mocap_30hz.tum" \
  --ref "$OUT/reference.tum" --start 31 --end 33 --quiet \
  --title "MoCap2GT, seconds 31-33: 30 Hz keyframes, SLERP, interpolating B-spline and the IMU fusion against the held-out 300 Hz rows" \
  -o "$OUT/plot_trajectories.png"
step "plot: errors over time of every method (eval --errors tables)"
"$DQPOSE" plot --errors "$OUT/errors_interp_slerp.csv" --errors "$OUT/errors_interp_bspline.csv" \
  --errors "$OUT/errors_fused.csv" --log-errors --height 900 \
  --title "Errors against the held-out 300 Hz rows (seconds 10-40)" -o "$OUT/plot_errors.png"

step "render: spot (scaled to 0.15 m) along seconds 12..16 of the fused trajectory (--camera auto, --ground)"
W=320 H=240 FPS=15 START=12
rm -rf "$OUT/frames"
mkdir -p "$OUT/frames"
# The whole window in view (--camera auto), a grid floor under it that takes the body's shadow,
# the path 3 px wide, opaque frames over a light grey-blue.
look=(--mesh "$ROOT/tests/data/meshes/spot.obj" --scale 0.15 --ground --draw-trajectory --path-width 3
      --background 0.86,0.89,0.93)
"$DQPOSE" render --trajectory "$OUT/fused.tum" "${look[@]}" --size "${W}x${H}" --camera auto \
  --start "$START" --end 16 --fps "$FPS" -o "$OUT/frames/frame_%04d.png"

# Contact sheet: every 4th frame over white, labelled with its number and time, 4 per row on
# grey (oiiotool: --over composites the image below the top of the stack over the top one).
sheet="(oiiotool not installed: no contact sheet; Debian: openimageio-tools)"
if command -v oiiotool >/dev/null; then
  step "contact sheet: every 4th frame (oiiotool --mosaic)"
  font=/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf
  args=()
  count=0
  for f in $(ls "$OUT"/frames/frame_*.png | awk 'NR % 4 == 1'); do
    k=$(basename "$f" .png)
    k=$((10#${k#frame_}))
    label="frame $k, t = $(awk -v k="$k" -v s="$START" -v f="$FPS" 'BEGIN { printf "%.2f", s + k / f }') s"
    args+=("$f" --pattern constant:color=1,1,1,1 "${W}x${H}" 4 --over)
    [ -f "$font" ] && args+=(--text:x=8:y=20:size=15:color=0.25,0.25,0.25:font="$font" "$label")
    count=$((count + 1))
  done
  cols=4 rows=$(( (count + 3) / 4 )) pad=6
  oiiotool "${args[@]}" --mosaic:pad=$pad "${cols}x${rows}" \
    --pattern constant:color=0.55,0.55,0.55,1 "$((cols * W + (cols - 1) * pad))x$((rows * H + (rows - 1) * pad))" 4 \
    --over --ch R,G,B -d uint8 -o "$OUT/contact_sheet.png"
  sheet="$OUT/contact_sheet.png ($count frames)"
fi
video="(ffmpeg not installed: no video; Debian: ffmpeg)"
if command -v ffmpeg >/dev/null; then
  step "video: a chase camera 1.6 m behind the body, seconds 12..20 at 30 fps (-o .mp4 pipes the frames to ffmpeg)"
  "$DQPOSE" render --trajectory "$OUT/fused.tum" "${look[@]}" --size 640x480 --fov 50 --follow 1.6 \
    --start "$START" --end 20 --fps 30 -o "$OUT/demo.mp4"
  video="$OUT/demo.mp4"
fi

cat >&2 <<EOF2

== outputs
  keyframes and reference   $OUT/mocap_30hz.tum, $OUT/reference.tum
  interpolated              $OUT/interp_slerp.tum, $OUT/interp_bspline.tum
  fused                     $OUT/fused.tum (report $OUT/fuse_report.json)
  per-pose errors           $OUT/errors_interp_slerp.csv, $OUT/errors_interp_bspline.csv, $OUT/errors_fused.csv
  plots                     $OUT/plot_trajectories.png, $OUT/plot_errors.png
  frames                    $OUT/frames/frame_0000.png ... ($(ls "$OUT"/frames | wc -l) frames)
  contact sheet             $sheet
  video                     $video
EOF2
