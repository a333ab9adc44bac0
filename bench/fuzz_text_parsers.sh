#!/usr/bin/env bash
# Fuzzes the text motion parsers (BVH, Unitree G1 CSV) with libFuzzer + ASan + UBSan.
#   bench/fuzz_text_parsers.sh [SECONDS]     (default 600; not part of CI)
# Needs clang-14 and libclang-rt-14-dev (Debian). New corpus entries and crash artifacts stay in
# build-fuzz/, never in the source tree; a crash exits non-zero and names the artifact.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-600}
out=build-fuzz
cmake -S . -B "$out/cmake" -G Ninja -DSCENEBOT_BUILD_TESTS=OFF -DSCENEBOT_BUILD_BENCH=OFF >/dev/null
cmake --build "$out/cmake" --target scenebot_msgs -j 2 >/dev/null  # generated IDL headers
clang++-14 -std=c++20 -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined \
  -I common/include -I idl/include -I "$out/cmake/idl/gen/include" -I /usr/include/eigen3 \
  tests/fuzz/fuzz_text_parsers.cpp common/src/motion/bvh.cpp common/src/motion/g1_csv.cpp \
  common/src/motion/motion.cpp -o "$out/fuzz_text_parsers"
mkdir -p "$out/corpus" "$out/artifacts"
"$out/fuzz_text_parsers" -max_total_time="$seconds" -print_final_stats=1 -artifact_prefix="$out/artifacts/" \
  "$out/corpus" tests/fuzz/corpus/bvh tests/fuzz/corpus/csv
