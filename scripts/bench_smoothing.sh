#!/usr/bin/env bash
# The smoothing benchmark (issue 12): what `gombf track --smooth` (One Euro filter) costs and gains.
#
#   scripts/bench_smoothing.sh [--tracker T.gmbf] [--model M.gfm] [--gentle DIR] [--fast DIR]
#                              [--check-gentle DIR] [--check-fast DIR] [--tune both|gentle|fast|none]
#                              [--clips "A.mpg B.mpg"] [--out DIR]
#
# (a) --tune SPEEDS (default both): one `gombf track-vs-dlib --no-dlib --smooth` run per speed on the
#     tracking benchmark's pseudo-videos with a grid of face-motion parameters (--smooth-variant
#     face_motion=MIN_CUTOFF,BETA,D_CUTOFF,1), each a column of the same run (the filter is post-processing:
#     the tracker runs once), plus the filter without the face-motion split's prediction (face_motion=...,0)
#     and the motion filtered with the shape's parameters without prediction (face_motion=0.5,16,1,0).
#     Prints median error, shake, residual jitter and lag per variant; the defaults were chosen on these
#     (largest shake reduction on the worse speed with the median up by at most 1% on each).
# (b) Both speeds with the shipped defaults (--smooth): raw vs smoothed median error (66 points), shake
#     = mean |e(t−1) − 2e(t) + e(t+1)| of the per-frame error, residual jitter, and the lag of the smoothed
#     landmarks behind the truth (the shift k at which the reported centroid at t is nearest the true one at
#     t − k; the added lag is smoothed minus raw), with the changes.
# (c) The same on a check set never used for tuning: pseudo-videos of the helen-train hold-out (the faces
#     `gombf train --exclude-holdout` never sees; 60 faces × 80 frames per speed, seeds 303 and 404), built
#     into $GOMBF_CACHE_DIR/bench-smoothing/ unless --check-gentle/--check-fast name folders.
# (d) Real clips without ground truth (GRID .mpg): `gombf track` raw and with --smooth; the mean
#     frame-to-frame second difference |x(t−1) − 2x(t) + x(t+1)| of the blendshapes δ (mean over the
#     expressions) and of yaw, pitch, roll (degrees), over frames tracked three in a row.
# The pseudo-videos are the tracking benchmark's (README "Tracking benchmark", 61 held-out afw faces x 80
# frames, 300VW layout); trackers start from the face detector as in `gombf track`.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"

tracker="/work/out/trackers/g1.gmbf" model="" gentle="/work/out/bench2/afw-gentle" fast="/work/out/bench2/afw-fast"
check_gentle="" check_fast="" tune="both" out="" clips=""
while (($#)); do
  case "$1" in
    --tracker) tracker="$2"; shift 2 ;;
    --model) model="$2"; shift 2 ;;
    --gentle) gentle="$2"; shift 2 ;;
    --fast) fast="$2"; shift 2 ;;
    --check-gentle) check_gentle="$2"; shift 2 ;;
    --check-fast) check_fast="$2"; shift 2 ;;
    --tune) tune="$2"; shift 2 ;;
    --clips) clips="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    -h|--help) sed -n '2,27p' "$0"; exit 0 ;;
    *) log "unknown option $1"; exit 2 ;;
  esac
done
[[ -f "$tracker" ]] || { log "tracker $tracker not found (--tracker)"; exit 2; }
for d in "$gentle" "$fast"; do [[ -d "$d" ]] || { log "benchmark videos $d not found (--gentle/--fast; scripts/bench_tracking.sh builds them)"; exit 2; }; done
[[ "$tune" =~ ^(both|gentle|fast|none)$ ]] || { log "--tune must be both, gentle, fast or none"; exit 2; }
if [[ -z "$clips" ]]; then clips="$(ls "$GOMBF_ROOT"/../shared/data/video/*.mpg 2>/dev/null | tr '\n' ' ' || true)"; fi

install_packages
build gombf_cli >&2
gombf="$GOMBF_BUILD_DIR/gombf"
[[ -n "$model" ]] || model="$(face_model_file)"
[[ -n "$out" ]] || out="$GOMBF_ROOT/out/bench-smoothing"
mkdir -p "$out"
videos_of() { case "$1" in gentle) echo "$gentle" ;; fast) echo "$fast" ;; esac; }

# Pooled rows of a track-vs-dlib pooled.csv: method, median, shake, residual jitter, lag, and the changes
# against the first (raw) row.
table() {
  awk -F, -v speed="$1" '
    NR == 1 { for (i = 1; i <= NF; i++) col[$i] = i; next }
    { m = $col["method"]; med = $col["median_66"]; sh = $col["shake_66"]; rj = $col["residual_jitter"]; lag = $col["lag_frames"]
      if (NR == 2) { med0 = med; sh0 = sh; rj0 = rj }
      printf "%-7s %-34s %8.4f %+7.1f%% %9.5f %+7.1f%% %9.5f %+7.1f%% %6s\n", speed, m, med, 100 * (med / med0 - 1),
             sh, 100 * (sh / sh0 - 1), rj, 100 * (rj / rj0 - 1), lag == "" ? "-" : sprintf("%.2f", lag) }' "$2"
}
header() {
  printf '%-7s %-34s %8s %8s %9s %8s %9s %8s %6s\n' speed method median change shake change "res.jit" change "lag(f)"
}

# (a) Tuning grid, one tracker run per speed (its default column serves (b) too).
tuned_speeds=()
case "$tune" in both) tuned_speeds=(gentle fast) ;; gentle|fast) tuned_speeds=("$tune") ;; esac
for speed in "${tuned_speeds[@]}"; do
  variants=()
  for min_cutoff in 1 2 4; do
    for beta in 8 16 32; do
      for d_cutoff in 4 8 16; do variants+=(--smooth-variant "face_motion=$min_cutoff,$beta,$d_cutoff,1"); done
    done
  done
  variants+=(--smooth-variant "face_motion=2,16,16,0")  # the split without the prediction
  variants+=(--smooth-variant "face_motion=0.5,16,1,0")  # the motion with the shape's parameters, no prediction
  log "tuning on the $speed pseudo-videos: $((${#variants[@]} / 2)) face-motion variants (one tracker run)"
  "$gombf" track-vs-dlib "$(videos_of "$speed")" --model "$model" --tracker "$tracker" --no-dlib --smooth \
    "${variants[@]}" --out "$out/tune-$speed" --overwrite > "$out/tune-$speed.log" 2>&1 || { cat "$out/tune-$speed.log" >&2; exit 1; }
  echo "== (a) tuning on $speed: face-motion One Euro parameters (min_cutoff Hz, beta per eye distance/s, d_cutoff Hz, predict) =="
  header
  table "$speed" "$out/tune-$speed/pooled.csv"
done

# (b), (c) The defaults on both speeds of the benchmark and of the check set.
defaults_vs_raw() {  # LABEL SPEED VIDEOS TUNED_RUN
  local label="$1" speed="$2" videos="$3" tuned="$4"
  if [[ -n "$tuned" ]]; then
    # The tuning run holds the default column already (the same tracker run).
    awk -F, 'NR == 1 || $1 == "'"$(basename "$tracker" .gmbf)"'" || $1 ~ /\+smoothed$/' "$tuned/pooled.csv" > "$out/$label.csv"
  else
    log "track-vs-dlib on $videos, raw and --smooth"
    "$gombf" track-vs-dlib "$videos" --model "$model" --tracker "$tracker" --no-dlib --smooth \
      --out "$out/$label" --overwrite > "$out/$label.log" 2>&1 || { cat "$out/$label.log" >&2; exit 1; }
    cp "$out/$label/pooled.csv" "$out/$label.csv"
  fi
  table "$speed" "$out/$label.csv"
}
echo "== (b) gombf track --smooth defaults vs raw, both speeds (afw benchmark: the tuning set) =="
header
for speed in gentle fast; do
  tuned=""; [[ " ${tuned_speeds[*]} " == *" $speed "* ]] && tuned="$out/tune-$speed"
  defaults_vs_raw "$speed" "$speed" "$(videos_of "$speed")" "$tuned"
done
echo "(66-point error / outer-eye distance, median over all frames; shake and residual jitter over three tracked frames in a row; lag of the landmark centroid behind the truth, frames at 30 fps)"

echo "== (c) the same on the check set (helen-train hold-out pseudo-videos, never used for tuning) =="
header
helen="$GOMBF_ROOT/../shared/data/faces/helen-train"
for speed in gentle fast; do
  dir="$check_gentle"; seed=303
  [[ "$speed" == fast ]] && { dir="$check_fast"; seed=404; }
  if [[ -z "$dir" ]]; then
    dir="$GOMBF_CACHE_DIR/bench-smoothing/helen-holdout-60x80-$speed-$seed"
    if [[ ! -f "$dir/complete" ]]; then
      [[ -d "$helen" ]] || { log "the check set needs $helen (or --check-$speed DIR)"; exit 2; }
      log "building the $speed check set -> $dir"
      rm -rf "$dir.partial" && mkdir -p "$dir.partial"
      "$gombf" synth warp-video --faces "$helen" --holdout-only --count 60 --frames 80 --width 640 --height 480 \
        --motion "$speed" --seed "$seed" -o "$dir.partial/videos" >&2
      touch "$dir.partial/complete" && rm -rf "$dir" && mv "$dir.partial" "$dir"
    fi
    dir="$dir/videos"
  fi
  defaults_vs_raw "check-$speed" "$speed" "$dir" ""
done

# (d) Real clips: second differences of δ and θ, raw vs smoothed.
second_difference() {  # tracking.csv -> "delta yaw pitch roll"
  awk -F, '
    NR == 1 { for (i = 1; i <= NF; i++) { if ($i == "yaw") y = i; if ($i == "tx") tx = i; if ($i == "x_0") x0 = i }
              e0 = tx + 3; e1 = x0 - 1; next }
    { ok[NR] = ($3 == 1); for (i = y; i <= e1; i++) v[NR, i] = $i; n = NR }
    END {
      for (r = 3; r <= n; r++) {
        if (!(ok[r - 2] && ok[r - 1] && ok[r])) continue
        c++
        for (i = e0; i <= e1; i++) { d = v[r - 2, i] - 2 * v[r - 1, i] + v[r, i]; sd += (d < 0 ? -d : d) }
        for (k = 0; k < 3; k++) { d = v[r - 2, y + k] - 2 * v[r - 1, y + k] + v[r, y + k]; sa[k] += (d < 0 ? -d : d) }
      }
      if (c == 0) { print "- - - -"; exit }
      printf "%.5f %.4f %.4f %.4f\n", sd / c / (e1 - e0 + 1), sa[0] / c, sa[1] / c, sa[2] / c
    }' "$1"
}
if [[ -n "${clips// /}" ]]; then
  echo "== (d) real clips (no ground truth): mean |x(t-1) - 2x(t) + x(t+1)| of δ (mean over expressions) and θ (degrees) =="
  printf '%-12s %-8s %9s %8s %8s %8s\n' clip run delta yaw pitch roll
  mkdir -p "$out/clips"
  for clip in $clips; do
    name="$(basename "$clip" .mpg)"
    for run in raw smooth; do
      flag=""; [[ "$run" == smooth ]] && flag="--smooth"
      "$gombf" track "$clip" --model "$model" --tracker "$tracker" --out "$out/clips/$name-$run" --quiet --no-pts --overwrite $flag \
        > "$out/clips/$name-$run.log" 2>&1 || { cat "$out/clips/$name-$run.log" >&2; exit 1; }
      read -r d yaw pitch roll < <(second_difference "$out/clips/$name-$run/tracking.csv")
      printf '%-12s %-8s %9s %8s %8s %8s\n' "$name" "$run" "$d" "$yaw" "$pitch" "$roll"
    done
  done
fi
