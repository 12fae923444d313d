#!/usr/bin/env bash
# The test command: installs missing packages, builds, imports the face model, runs every test.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
install_packages
build
export GOMBF_MODEL="${GOMBF_MODEL:-$(face_model_file)}"
cd "$GOMBF_BUILD_DIR"
ctest --output-on-failure -j "$GOMBF_JOBS" --timeout 900 "$@"
