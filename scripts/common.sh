# Sourced by the other scripts: paths, package installation, configure + build, face model import.
set -euo pipefail
GOMBF_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
GOMBF_BUILD_DIR="${GOMBF_BUILD_DIR:-$GOMBF_ROOT/build/release}"
GOMBF_CACHE_DIR="${GOMBF_CACHE_DIR:-${XDG_CACHE_HOME:-$HOME/.cache}/gombf}"
GOMBF_JOBS="${GOMBF_JOBS:-$(nproc)}"

log() { printf '[gombf] %s\n' "$*" >&2; }

# Installs every package in scripts/debian-packages.txt that is not installed yet.
install_packages() {
  local wanted missing=()
  while read -r wanted; do
    [[ -z "$wanted" || "$wanted" == \#* ]] && continue
    dpkg-query -W -f='${Status}' "$wanted" 2>/dev/null | grep -q "install ok installed" || missing+=("$wanted")
  done < "$GOMBF_ROOT/scripts/debian-packages.txt"
  if ((${#missing[@]})); then
    log "installing Debian packages: ${missing[*]}"
    local sudo=""
    [[ $(id -u) -ne 0 ]] && sudo="sudo"
    $sudo apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
  fi
}

# Configures (once) and builds the given targets (default: everything).
build() {
  if [[ ! -f "$GOMBF_BUILD_DIR/CMakeCache.txt" ]]; then
    cmake -S "$GOMBF_ROOT" -B "$GOMBF_BUILD_DIR" -DCMAKE_BUILD_TYPE=Release >/dev/null
  fi
  if (($#)); then
    cmake --build "$GOMBF_BUILD_DIR" -j "$GOMBF_JOBS" --target "$@"
  else
    cmake --build "$GOMBF_BUILD_DIR" -j "$GOMBF_JOBS"
  fi
}

# Where the ICT-FaceKit files are: $GOMBF_ICT_DIR, else ../shared/data/ict-facekit, else a shallow
# clone of github.com/ICT-VGL/ICT-FaceKit into the cache.
ict_source_dir() {
  if [[ -n "${GOMBF_ICT_DIR:-}" ]]; then
    echo "$GOMBF_ICT_DIR"
  elif [[ -d "$GOMBF_ROOT/../shared/data/ict-facekit" ]]; then
    echo "$(cd "$GOMBF_ROOT/../shared/data/ict-facekit" && pwd)"
  else
    local clone="$GOMBF_CACHE_DIR/ICT-FaceKit"
    if [[ ! -d "$clone/FaceXModel" ]]; then
      log "cloning ICT-FaceKit into $clone"
      git clone --depth 1 https://github.com/ICT-VGL/ICT-FaceKit.git "$clone" >&2
    fi
    echo "$clone"
  fi
}

# Imports the ICT model once into the cache and prints the .gfm path. The cache name carries a hash of
# the importer's sources, so a changed importer re-imports instead of serving a stale model.
face_model_file() {
  local importer_hash
  importer_hash="$(cat "$GOMBF_ROOT"/src/gombf/model/*.cc "$GOMBF_ROOT"/src/gombf/model/detail/*.cc \
                   "$GOMBF_ROOT"/src/gombf/core/binary_file.cc 2>/dev/null | sha256sum | cut -c1-12)"
  local model="$GOMBF_CACHE_DIR/ict-face-model-$importer_hash.gfm"
  if [[ ! -f "$model" ]]; then
    local source
    source="$(ict_source_dir)"
    mkdir -p "$GOMBF_CACHE_DIR"
    log "importing the ICT face model from $source (once; cached at $model)"
    "$GOMBF_BUILD_DIR/gombf" model import-ict "$source" -o "$model" >&2
  fi
  # The commands' default --model is $GOMBF_CACHE_DIR/ict-face-model.gfm: point it at the current import.
  ln -sfn "$model" "$GOMBF_CACHE_DIR/ict-face-model.gfm"
  echo "$model"
}
