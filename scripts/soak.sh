#!/usr/bin/env bash
# Long-run check of `gombf track`: tracks INPUT niced and samples the process's resident memory
# (/proc/PID/status VmRSS) and the frames written so far (rows of tracking.csv) every INTERVAL seconds,
# so memory growth and fps drift over the run can be read off one CSV.
#
#   scripts/soak.sh INPUT OUT_DIR [INTERVAL_S] -- [extra gombf track options]
#
# Writes OUT_DIR/soak.csv (elapsed_s, rss_kb, frames, fps_since_last_sample, cpu_ms_per_frame since the
# last sample), OUT_DIR/track.log, and prints the RSS, fps and CPU time per frame of the first and last
# tenth of the run. On a shared machine the wall fps follows the load; the CPU time per frame
# (utime + stime of /proc/PID/stat) does not, so it is the figure that shows drift. The tracker and model default to
# $GOMBF_TRACKER (else /work/out/trackers/g1.gmbf) and the imported face model; $GOMBF_BIN picks the
# binary (default build/release/gombf).
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
input="${1:?usage: soak.sh INPUT OUT_DIR [INTERVAL_S] -- [track options]}"
out="${2:?usage: soak.sh INPUT OUT_DIR [INTERVAL_S] -- [track options]}"
interval="${3:-10}"
shift 2; (($#)) && [[ "$1" != "--" ]] && shift
[[ "${1:-}" == "--" ]] && shift
bin="${GOMBF_BIN:-$GOMBF_BUILD_DIR/gombf}"
tracker="${GOMBF_TRACKER:-/work/out/trackers/g1.gmbf}"
model="${GOMBF_MODEL:-$(face_model_file)}"
mkdir -p "$out"
run="$out/run"

nice -n 15 "$bin" track "$input" --model "$model" --tracker "$tracker" --out "$run" --quiet "$@" \
  >"$out/track.log" 2>&1 &
pid=$!
start=$(date +%s.%N)
echo "elapsed_s,rss_kb,frames,fps_since_last_sample,cpu_ms_per_frame" >"$out/soak.csv"
last_t=0
last_frames=0
last_ticks=0
ticks_per_s=$(getconf CLK_TCK)
while kill -0 "$pid" 2>/dev/null; do
  rss=$(awk '/^VmRSS:/ {print $2}' "/proc/$pid/status" 2>/dev/null || true)
  [[ -z "$rss" ]] && break
  now=$(date +%s.%N)
  t=$(awk -v a="$now" -v b="$start" 'BEGIN {printf "%.1f", a - b}')
  frames=0
  [[ -f "$run/tracking.csv" ]] && frames=$(($(wc -l <"$run/tracking.csv") - 1))
  ((frames < 0)) && frames=0
  ticks=$(awk '{print $14 + $15}' "/proc/$pid/stat" 2>/dev/null || echo "$last_ticks")
  fps=$(awk -v f="$frames" -v lf="$last_frames" -v t="$t" -v lt="$last_t" \
        'BEGIN {if (t > lt) printf "%.1f", (f - lf) / (t - lt); else print 0}')
  cpu=$(awk -v f="$frames" -v lf="$last_frames" -v c="$ticks" -v lc="$last_ticks" -v hz="$ticks_per_s" \
        'BEGIN {if (f > lf) printf "%.3f", 1000 * (c - lc) / hz / (f - lf); else print 0}')
  echo "$t,$rss,$frames,$fps,$cpu" >>"$out/soak.csv"
  last_t=$t
  last_frames=$frames
  last_ticks=$ticks
  sleep "$interval"
done
wait "$pid"
rc=$?
log "gombf track exited with $rc after $(tail -1 "$out/soak.csv" | cut -d, -f1) s"
# First and last tenth of the samples that saw frames (the first samples cover the start-up).
awk -F, 'NR > 1 && $2 > m {m = $2} NR > 1 && $3 > 0 {n++; t[n] = $1; r[n] = $2; f[n] = $3; s[n] = $4; c[n] = $5}
  END {
    if (n < 3) {print "too few samples"; exit}
    k = int(n / 10); if (k < 1) k = 1
    for (i = 2; i <= 1 + k; i++) {fa += s[i]; ra += r[i]; ca += c[i]}
    for (i = n - k + 1; i <= n; i++) {fb += s[i]; rb += r[i]; cb += c[i]}
    printf "samples %d, frames %d in %.0f s\n", n, f[n], t[n]
    printf "RSS   first tenth %.1f MB, last tenth %.1f MB, max %.1f MB\n", ra / k / 1024, rb / k / 1024, m / 1024
    printf "fps   first tenth %.1f, last tenth %.1f\n", fa / k, fb / k
    printf "CPU   first tenth %.2f ms/frame, last tenth %.2f ms/frame\n", ca / k, cb / k
  }' "$out/soak.csv"
exit "$rc"
