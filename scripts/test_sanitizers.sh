#!/usr/bin/env bash
# The sanitizer stages of CI; scripts/test.sh runs them after the normal build and tests.
#   asan: AddressSanitizer + UndefinedBehaviorSanitizer (SCENEBOT_SANITIZE=ON, build-asan/): every test
#         labelled `unit` but the libtorch ones (label `torch`: ppo_test, retarget_cli_test), which
#         includes the fuzz targets replaying their corpora (label `fuzz`, tests/fuzz).
#   tsan: ThreadSanitizer (SCENEBOT_SANITIZE=thread, build-tsan/): the transport tests (label
#         `transport`: transport_unit_test and the interop tests between processes for every vendor
#         pair), with scripts/tsan.supp for the races TSan reports inside the DDS libraries.
#   scripts/test_sanitizers.sh [asan] [tsan]      (default: both; BUILD_JOBS, default 2)
# Each stage prints how long its build and its tests took. Needs what scripts/setup.sh installs.
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=${BUILD_JOBS:-2}
stages=("$@")
[ ${#stages[@]} -gt 0 ] || stages=(asan tsan)

# -O1 -g1 (line tables only): what the sanitizers' documentation advises, and half the compile time of
# RelWithDebInfo's -O2 -g (measured on services/odometry's lio_estimator.cpp under ASan: 65 s vs 132 s).
configure() {  # configure DIR SANITIZE
  cmake -S . -B "$1" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSCENEBOT_SANITIZE="$2" -DSCENEBOT_BUILD_BENCH=OFF \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" >/dev/null
}

for stage in "${stages[@]}"; do
  t0=$(date +%s)
  case "$stage" in
    asan)
      configure build-asan ON
      cmake --build build-asan -j "$jobs" --target scenebot-unit-tests
      t1=$(date +%s)
      # Fast DDS 2.9 deletes a reader's buffers with a mismatched operator delete (DESIGN.md).
      (cd build-asan && ASAN_OPTIONS=new_delete_type_mismatch=0:detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
        ctest -j "$jobs" -L unit -LE torch --output-on-failure --timeout 600)
      ;;
    tsan)
      configure build-tsan thread
      cmake --build build-tsan -j "$jobs" --target transport_unit_test transport_interop_test scenebot-dds-probe
      t1=$(date +%s)
      (cd build-tsan && TSAN_OPTIONS="suppressions=$PWD/../scripts/tsan.supp second_deadlock_stack=1 halt_on_error=0" \
        ctest -j "$jobs" -L transport --output-on-failure --timeout 600)
      ;;
    *)
      echo "test_sanitizers: unknown stage '$stage' (asan, tsan)" >&2
      exit 2
      ;;
  esac
  t2=$(date +%s)
  # the CPU time too (children's user and sys, all stages so far): on a shared machine the wall time
  # says as much about the neighbours
  echo "test_sanitizers: $stage: build $((t1 - t0)) s, tests $((t2 - t1)) s (wall); CPU so far (user sys of this shell, then of its children):"
  times
done
