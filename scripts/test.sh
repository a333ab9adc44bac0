#!/usr/bin/env bash
# Sets up a fresh Debian 12 machine, builds SceneBot and runs every test with ctest; with
# SCENEBOT_SANITIZERS=1 also the sanitizer stages (scripts/test_sanitizers.sh: the unit tests under
# ASan + UBSan, the transport tests under TSan). Off by default until a CI run has timed them.
#   scripts/test.sh                 # default build in build/
#   SCENEBOT_SANITIZERS=1 scripts/test.sh                                # then build-asan/ and build-tsan/
#   BUILD_DIR=build-asan CMAKE_ARGS=-DSCENEBOT_SANITIZE=ON scripts/test.sh   # everything under ASan + UBSan
set -euo pipefail
cd "$(dirname "$0")/.."
build=${BUILD_DIR:-build}
[ "${SCENEBOT_SKIP_SETUP:-0}" = 1 ] || bash scripts/setup.sh
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo ${CMAKE_ARGS:-}
cmake --build "$build" -j 2
(cd "$build" && ctest -j 2 --output-on-failure --timeout 300)
# a sanitizer build of its own (CMAKE_ARGS) needs no second pass
if [ "${SCENEBOT_SANITIZERS:-0}" = 1 ] && [ -z "${CMAKE_ARGS:-}" ]; then
  bash scripts/test_sanitizers.sh
fi
