#!/usr/bin/env bash
# The demo: installs missing packages, builds, imports the face model and shows gombf working end to
# end, writing everything to out/demo/.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
install_packages
build gombf_cli
model="$(face_model_file)"
exec "$GOMBF_BUILD_DIR/gombf" demo --model "$model" --out "$GOMBF_ROOT/out/demo" "$@"
