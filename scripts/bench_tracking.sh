#!/usr/bin/env bash
# The tracking benchmark (issue 11): trackers against dlib on held-out webcam-scale pseudo-videos.
#
#   scripts/bench_tracking.sh --tracker A.gmbf[,B.gmbf] [--tracker C.gmbf] [--model M.gfm]
#                             [--faces 0] [--frames 80] [--speeds gentle,fast] [--init-from-annotations]
#                             [--starts L] [--dlib-predictor P.dat[,Q.dat]] [--out DIR]
#
# (a) Builds the benchmark once into $GOMBF_CACHE_DIR/bench-tracking/: the afw faces of the fixed hold-out
#     (../shared/data/faces/afw, `warp-video --holdout-only`: the 61 faces `gombf train --exclude-holdout`
#     never sees; `--faces N` takes N of them spread over the sorted listing, 0 all), each made into a
#     640×480 pseudo-video of `--frames` frames by `gombf synth warp-video` at webcam scale (outer-eye
#     distance 55–85 px, ±18° roll, ±15% scale, brightness, noise σ 3, JPEG 80, upside-down blurred
#     background), once per speed: gentle (mean landmark motion 0.02 eye distances per frame, seed 101)
#     and fast (0.09, peaks near 0.2, seed 202). The cache name holds the sizes and a hash of the
#     warp-video sources, so a changed generator builds a new benchmark instead of reusing a stale one.
# (b) Runs `gombf track-vs-dlib` with the trackers on each speed (out/bench-tracking/<speed>/:
#     comparison.md, comparison.json, pooled.csv, errors.csv) and prints the pooled figures per speed:
#     median, mean, failure share (> 0.08 or no result), AUC@0.08 (66 points) of each tracker and dlib, and
#     the ratios tracker median / dlib median and tracker failure share / dlib failure share.
# --dlib-predictor P.dat (e.g. `gombf train-dlib`'s predictor trained without the hold-out): one more dlib
#     per-frame column per file, named by its stem, and the ratios against the first of them ("fair").
#     "dlib" stays the shipped model, which was trained on these very faces (iBUG 300-W holds all of AFW).
# Quick run: --faces 4 --frames 30.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"

trackers=() predictors=() model="" faces=0 frames=80 speeds="gentle,fast" init="" starts="" out=""
while (($#)); do
  case "$1" in
    --tracker) trackers+=("$2"); shift 2 ;;
    --model) model="$2"; shift 2 ;;
    --faces) faces="$2"; shift 2 ;;
    --frames) frames="$2"; shift 2 ;;
    --speeds) speeds="$2"; shift 2 ;;
    --init-from-annotations) init="--init-from-annotations"; shift ;;
    --starts) starts="$2"; shift 2 ;;
    --dlib-predictor) predictors+=("$2"); shift 2 ;;
    --out) out="$2"; shift 2 ;;
    -h|--help) sed -n '2,24p' "$0"; exit 0 ;;
    *) log "unknown option $1"; exit 2 ;;
  esac
done
((${#trackers[@]})) || { log "give --tracker T.gmbf (several: A.gmbf,B.gmbf or --tracker repeated)"; exit 2; }
[[ "$faces" =~ ^[0-9]+$ && "$frames" =~ ^[1-9][0-9]*$ ]] || { log "--faces (0: all) and --frames (> 0) must be whole numbers"; exit 2; }
afw="$GOMBF_ROOT/../shared/data/faces/afw"
[[ -d "$afw" ]] || { log "missing $afw (the shared data): the benchmark is built from it"; exit 2; }
afw="$(cd "$afw" && pwd)"

install_packages
build gombf_cli >&2
gombf="$GOMBF_BUILD_DIR/gombf"
[[ -n "$model" ]] || model="$(face_model_file)"
[[ -n "$out" ]] || out="$GOMBF_ROOT/out/bench-tracking"
tracker_list="$(IFS=,; echo "${trackers[*]}")"
mkdir -p "$out"

seed_of() { case "$1" in gentle) echo 101 ;; fast) echo 202 ;; *) log "unknown speed $1 (gentle or fast)"; exit 2 ;; esac; }
generator_hash="$(cat "$GOMBF_ROOT/src/gombf/synthesis/warp_video.cc" "$GOMBF_ROOT/src/gombf/synthesis/warp_video.h" \
                  | sha256sum | cut -c1-10)"

# (a) The benchmark videos, once per speed (built in a temporary folder, then renamed: never half-made).
benchmark_dir() { echo "$GOMBF_CACHE_DIR/bench-tracking/afw-${faces}x${frames}-$1-$generator_hash"; }
IFS=, read -r -a speed_list <<< "$speeds"
for speed in "${speed_list[@]}"; do
  dir="$(benchmark_dir "$speed")"
  [[ -f "$dir/complete" ]] && continue
  seed="$(seed_of "$speed")"
  log "building the $speed benchmark: $faces afw faces x $frames frames -> $dir"
  rm -rf "$dir.partial"
  mkdir -p "$dir.partial"
  "$gombf" synth warp-video --faces "$afw" --holdout-only --count "$faces" --frames "$frames" --width 640 --height 480 \
    --motion "$speed" --seed "$seed" -o "$dir.partial/videos" >&2
  echo "gombf synth warp-video --faces $afw --holdout-only --count $faces --frames $frames --width 640 --height 480 --motion $speed --seed $seed" \
    > "$dir.partial/command.txt"
  touch "$dir.partial/complete"
  rm -rf "$dir"
  mv "$dir.partial" "$dir"
done

# (b) track-vs-dlib on each speed; trackers run one video at a time, dlib on the same frames.
extra=()
[[ -n "$init" ]] && extra+=("$init")
[[ -n "$starts" ]] && extra+=(--starts "$starts")
if ((${#predictors[@]})); then
  for p in "${predictors[@]}"; do
    IFS=, read -r -a items <<< "$p"
    for item in "${items[@]}"; do [[ -f "$item" ]] || { log "--dlib-predictor: $item not found"; exit 2; }; done
  done
  extra+=(--dlib-predictor "$(IFS=,; echo "${predictors[*]}")")
fi
for speed in "${speed_list[@]}"; do
  log "track-vs-dlib on the $speed benchmark ($tracker_list)"
  "$gombf" track-vs-dlib "$(benchmark_dir "$speed")/videos" --model "$model" --tracker "$tracker_list" \
    --out "$out/$speed" --overwrite "${extra[@]}" > "$out/$speed.log" 2>&1 || { cat "$out/$speed.log" >&2; exit 1; }
done

# The compact table, from each speed's pooled.csv (plain awk).
echo "== tracking benchmark: $faces afw faces x $frames frames, 640x480, trackers initialised from ${init:+the annotations}${init:-the face detector} =="
fair_header=()
if ((${#predictors[@]})); then fair_header=("med/fair" "fail/fair"); fi
printf '%-7s %-22s %7s %7s %8s %7s %12s %12s' speed method median mean failures AUC@0.08 "med/dlib" "fail/dlib"
if ((${#fair_header[@]})); then printf ' %12s %12s' "${fair_header[@]}"; fi
printf '\n'
for speed in "${speed_list[@]}"; do
  # d: the shipped model's column ("dlib"); f: the first other dlib column (--dlib-predictor), if any.
  awk -F, -v speed="$speed" -v with_fair="${#fair_header[@]}" '
    NR == 1 { for (i = 1; i <= NF; i++) col[$i] = i; next }
    { name[NR] = $col["method"]; kind[NR] = $col["kind"]; med[NR] = $col["median_66"]; mean[NR] = $col["mean_66"]
      fail[NR] = $col["failure_share_66"]; auc[NR] = $col["auc_66"]
      if (kind[NR] == "dlib" && name[NR] == "dlib") d = NR
      else if (kind[NR] == "dlib" && !f) f = NR
      n = NR }
    function show(v, f) { return v == "" ? "-" : sprintf(f, v) }
    function ratio(a, b) { return (a == "" || b == "" || b == 0) ? "-" : sprintf("%.3f", a / b) }
    END {
      for (r = 2; r <= n; r++) {
        printf "%-7s %-22s %7s %7s %8s %7s %12s %12s", speed, name[r], show(med[r], "%.4f"), show(mean[r], "%.4f"),
               show(fail[r] * 100, "%.1f%%"), show(auc[r], "%.3f"),
               (kind[r] == "dlib" || !d) ? "" : ratio(med[r], med[d]), (kind[r] == "dlib" || !d) ? "" : ratio(fail[r], fail[d])
        if (with_fair > 0)
          printf " %12s %12s", (kind[r] == "dlib" || !f) ? "" : ratio(med[r], med[f]), (kind[r] == "dlib" || !f) ? "" : ratio(fail[r], fail[f])
        printf "\n"
      }
    }' "$out/$speed/pooled.csv"
done
echo "(66-point error / outer-eye distance; median over all frames, no result = worst; reports: $out/<speed>/comparison.md)"
if ((${#fair_header[@]})); then
  echo "(dlib = the shipped model, trained on these faces; fair = the first --dlib-predictor: ${predictors[0]%%,*})"
fi
