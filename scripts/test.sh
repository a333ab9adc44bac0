#!/usr/bin/env bash
# Sets up a fresh Debian 12 machine, builds SceneBot and runs every test with ctest.
#   scripts/test.sh                 # default build in build/
#   BUILD_DIR=build-asan CMAKE_ARGS=-DSCENEBOT_SANITIZE=ON scripts/test.sh
set -euo pipefail
cd "$(dirname "$0")/.."
build=${BUILD_DIR:-build}
[ "${SCENEBOT_SKIP_SETUP:-0}" = 1 ] || bash scripts/setup.sh
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo ${CMAKE_ARGS:-}
cmake --build "$build" -j 2
cd "$build"
ctest -j 2 --output-on-failure --timeout 300
