#!/usr/bin/env bash
# The smoothing benchmark (issue 12): what `gombf track --smooth` (One Euro filter) costs and gains.
#
#   scripts/bench_smoothing.sh [--tracker T.gmbf] [--model M.gfm] [--gentle DIR] [--fast DIR]
#                              [--tune gentle|fast|none] [--clips "A.mpg B.mpg"] [--out DIR]
#
# (a) --tune SPEED (default gentle): one `gombf track-vs-dlib --no-dlib` run on that speed's pseudo-videos
#     with a grid of landmark parameters (--smooth-variant landmarks=MIN_CUTOFF,BETA), each a column of the
#     same run (the filter is post-processing: the tracker runs once). Prints median error, shake, residual
#     jitter and lag per variant, so the defaults can be chosen on ONE speed.
# (b) Both speeds with the shipped defaults (--smooth): raw vs smoothed median error (66 points), shake
#     = mean |e(t−1) − 2e(t) + e(t+1)| of the per-frame error, residual jitter, and the lag of the smoothed
#     landmarks behind the truth (the shift k at which the reported centroid at t is nearest the true one at
#     t − k; the added lag is smoothed minus raw), with the changes.
# (c) Real clips without ground truth (GRID .mpg): `gombf track` raw and with --smooth; the mean
#     frame-to-frame second difference |x(t−1) − 2x(t) + x(t+1)| of the blendshapes δ (mean over the
#     expressions) and of yaw, pitch, roll (degrees), over frames tracked three in a row.
# The pseudo-videos are the tracking benchmark's (README "Tracking benchmark", 61 held-out afw faces x 80
# frames, 300VW layout); trackers start from the face detector as in `gombf track`.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"

tracker="/work/out/trackers/g1.gmbf" model="" gentle="/work/out/bench2/afw-gentle" fast="/work/out/bench2/afw-fast"
tune="gentle" out="" clips=""
while (($#)); do
  case "$1" in
    --tracker) tracker="$2"; shift 2 ;;
    --model) model="$2"; shift 2 ;;
    --gentle) gentle="$2"; shift 2 ;;
    --fast) fast="$2"; shift 2 ;;
    --tune) tune="$2"; shift 2 ;;
    --clips) clips="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    -h|--help) sed -n '2,20p' "$0"; exit 0 ;;
    *) log "unknown option $1"; exit 2 ;;
  esac
done
[[ -f "$tracker" ]] || { log "tracker $tracker not found (--tracker)"; exit 2; }
for d in "$gentle" "$fast"; do [[ -d "$d" ]] || { log "benchmark videos $d not found (--gentle/--fast; scripts/bench_tracking.sh builds them)"; exit 2; }; done
[[ "$tune" =~ ^(gentle|fast|none)$ ]] || { log "--tune must be gentle, fast or none"; exit 2; }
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

# (a) Tuning grid on one speed.
if [[ "$tune" != none ]]; then
  variants=()
  for min_cutoff in 0.5 1 2 4; do
    for beta in 0 2 8 16 32; do variants+=(--smooth-variant "landmarks=$min_cutoff,$beta,1"); done
    variants+=(--smooth-variant "landmarks=$min_cutoff,16,4")  # a faster speed estimate
  done
  log "tuning on the $tune pseudo-videos: ${#variants[@]} / 2 landmark variants (one tracker run)"
  "$gombf" track-vs-dlib "$(videos_of "$tune")" --model "$model" --tracker "$tracker" --no-dlib --smooth \
    "${variants[@]}" --out "$out/tune-$tune" --overwrite > "$out/tune-$tune.log" 2>&1 || { cat "$out/tune-$tune.log" >&2; exit 1; }
  echo "== (a) tuning on $tune: landmark One Euro parameters (min_cutoff Hz, beta per eye distance/s) =="
  header
  table "$tune" "$out/tune-$tune/pooled.csv"
fi

# (b) The defaults on both speeds.
echo "== (b) gombf track --smooth defaults vs raw, both speeds =="
header
for speed in gentle fast; do
  if [[ "$tune" == "$speed" ]]; then
    # The tuning run holds the default column already (the same tracker run).
    awk -F, 'NR == 1 || $1 == "'"$(basename "$tracker" .gmbf)"'" || $1 ~ /\+smoothed$/' "$out/tune-$speed/pooled.csv" > "$out/$speed.csv"
  else
    log "track-vs-dlib on the $speed pseudo-videos, raw and --smooth"
    "$gombf" track-vs-dlib "$(videos_of "$speed")" --model "$model" --tracker "$tracker" --no-dlib --smooth \
      --out "$out/$speed" --overwrite > "$out/$speed.log" 2>&1 || { cat "$out/$speed.log" >&2; exit 1; }
    cp "$out/$speed/pooled.csv" "$out/$speed.csv"
  fi
  table "$speed" "$out/$speed.csv"
done
echo "(66-point error / outer-eye distance, median over all frames; shake and residual jitter over three tracked frames in a row; lag of the landmark centroid behind the truth, frames at 30 fps)"

# (c) Real clips: second differences of δ and θ, raw vs smoothed.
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
  echo "== (c) real clips (no ground truth): mean |x(t-1) - 2x(t) + x(t+1)| of δ (mean over expressions) and θ (degrees) =="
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
