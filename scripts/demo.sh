#!/usr/bin/env bash
# Sets up a fresh Debian 12 machine, builds SceneBot and runs `scenebot demo` (extra arguments go to it).
set -euo pipefail
cd "$(dirname "$0")/.."
[ "${SCENEBOT_SKIP_SETUP:-0}" = 1 ] || bash scripts/setup.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo
cmake --build build -j 2
build/bin/scenebot demo "$@"
