#!/usr/bin/env bash
# Sets up a fresh Debian 12 machine, builds SceneBot and runs every test with ctest, then the
# sanitizer stages (scripts/test_sanitizers.sh: the unit tests under ASan + UBSan in build-asan/, the
# transport tests under TSan in build-tsan/; about 15 minutes on 2 cores, SCENEBOT_SANITIZERS=0 skips them).
#   scripts/test.sh                 # default build in build/, then the sanitizer stages
#   SCENEBOT_SANITIZERS=0 scripts/test.sh                                # without them
#   BUILD_DIR=build-asan CMAKE_ARGS=-DSCENEBOT_SANITIZE=ON scripts/test.sh   # everything under ASan + UBSan
set -euo pipefail
cd "$(dirname "$0")/.."
build=${BUILD_DIR:-build}
[ "${SCENEBOT_SKIP_SETUP:-0}" = 1 ] || bash scripts/setup.sh
bash scripts/check_format.sh  # files changed since the check was added read as clang-format writes them
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo ${CMAKE_ARGS:-}
cmake --build "$build" -j 2
# a failed test runs once more (README "Run every test": the real-time loop tests hold 60 ms and
# 6 cm bounds on 2 shared cores); one that fails twice fails the run
(cd "$build" && ctest -j 2 --output-on-failure --timeout 300 --repeat until-pass:2)
# a sanitizer build of its own (CMAKE_ARGS) needs no second pass
if [ "${SCENEBOT_SANITIZERS:-1}" = 1 ] && [ -z "${CMAKE_ARGS:-}" ]; then
  bash scripts/test_sanitizers.sh
fi
