#!/usr/bin/env bash
# Speed of the whole `gombf track` loop on a 640×480 video: decode, regression (L starts), CSV and .pts
# writing, with the per-part breakdown from summary.json.
#
#   scripts/bench_track.sh --tracker T.gmbf [--model M.gfm] [--frames N] [--starts L] [--threads N]
#                          [--video FILE] [--overlay]
#
# Without --video, a 640×480 test video is made once (cached in $GOMBF_CACHE_DIR/bench-track/): a HELEN
# face moved along a smooth path by `gombf synth warp-video`, encoded as MPEG-4 by ffmpeg. The
# steady figure leaves out the frames where the face detector ran (first frame, re-initialisations),
# as the speed target does.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"

tracker="" model="" frames=300 starts=20 threads=1 video="" overlay=""
while (($#)); do
  case "$1" in
    --tracker) tracker="$2"; shift 2 ;;
    --model) model="$2"; shift 2 ;;
    --frames) frames="$2"; shift 2 ;;
    --starts) starts="$2"; shift 2 ;;
    --threads) threads="$2"; shift 2 ;;
    --video) video="$2"; shift 2 ;;
    --overlay) overlay="--overlay"; shift ;;
    -h|--help) sed -n '2,11p' "$0"; exit 0 ;;
    *) log "unknown option $1"; exit 2 ;;
  esac
done
[[ -n "$tracker" ]] || { log "give --tracker T.gmbf (train one with gombf train)"; exit 2; }
[[ -f "$GOMBF_BUILD_DIR/gombf" ]] || build gombf_cli
gombf="$GOMBF_BUILD_DIR/gombf"
[[ -n "$model" ]] || model="$(face_model_file)"

if [[ -z "$video" ]]; then
  cache="$GOMBF_CACHE_DIR/bench-track"
  video="$cache/warp-${frames}.mp4"
  if [[ ! -f "$video" ]]; then
    still="$GOMBF_ROOT/../shared/data/faces/helen-train/100032540_1.jpg"
    [[ -f "$still" ]] || { log "missing $still (the shared data); pass --video FILE instead"; exit 2; }
    mkdir -p "$cache"
    log "making a ${frames}-frame 640x480 test video in $cache"
    rm -rf "$cache/warp"
    "$gombf" synth warp-video --image "$still" --out "$cache/warp" --frames "$frames" --width 640 --height 480 \
      --seed 3 >/dev/null
    ffmpeg -loglevel error -y -framerate 25 -i "$cache/warp/imgs/%06d.jpg" -c:v mpeg4 -q:v 3 "$video"
  fi
fi

out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
log "tracking $video (L = $starts, threads = $threads)"
"$gombf" track "$video" --model "$model" --tracker "$tracker" --out "$out" --starts "$starts" \
  --threads "$threads" --quiet $overlay

# The breakdown, from summary.json (plain awk: no jq or python needed).
summary="$out/summary.json"
part_lines() {
  # Prints "name ms_per_frame fps frames" for each part.
  awk '
    /"(decode|regression|init|writing|overlay|steady)": \{/ { gsub(/[":{ ]/, "", $1); part=$1 }
    part && /"fps"/ { gsub(/[",]/, "", $2); fps[part]=$2 }
    part && /"frames"/ { gsub(/[",]/, "", $2); n[part]=$2 }
    part && /"ms_per_frame"/ && !/cpu/ { gsub(/[",]/, "", $2); ms[part]=$2 }
    part && /"cpu_ms_per_frame"/ { gsub(/[",]/, "", $2); cpu[part]=$2 }
    part && /\}/ { order[++k]=part; part="" }
    END {
      for (i = 1; i <= k; i++) { p = order[i]; printf "%-11s %8.3f ms/frame %9.1f fps   cpu %7.3f ms/frame  (%s frames)\n", p, ms[p], fps[p], cpu[p], n[p] }
      # Load-independent estimate: the decoder thread and the main thread each need their CPU time per
      # frame; on two free cores the slower of them sets the rate.
      main = cpu["steady"]; dec = cpu["decode"]; bound = main > dec ? main : dec
      if (bound > 0) printf "cpu-bound estimate on 2 free cores: %.1f fps (main thread %.3f ms, decoder %.3f ms per frame)\n", 1000 / bound, main, dec
    }
  ' "$summary"
}
echo "== gombf track speed: $(basename "$video"), L = $starts, $(nproc) cores =="
part_lines
grep -E '^  "(frames|tracked|share_tracked|reinitialisations|steady_fps|overall_fps)"' "$summary" | tr -d ' ,"' | sed 's/:/ = /'
