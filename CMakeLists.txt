cmake_minimum_required(VERSION 3.25)
project(scenebot VERSION 0.1.0 LANGUAGES C CXX)

# --- options -----------------------------------------------------------------------------------
option(SCENEBOT_WITH_FASTDDS "Build the Fast DDS transport backend" ON)
option(SCENEBOT_WITH_CYCLONEDDS "Build the Cyclone DDS transport backend" ON)
# SCENEBOT_SANITIZE: OFF, ON (AddressSanitizer + UndefinedBehaviorSanitizer) or thread (ThreadSanitizer).
set(SCENEBOT_SANITIZE OFF CACHE STRING "Sanitizers: OFF, ON (ASan + UBSan) or thread (TSan)")
set_property(CACHE SCENEBOT_SANITIZE PROPERTY STRINGS OFF ON thread)
# SCENEBOT_FUZZ: the libFuzzer targets of tests/fuzz (needs clang, e.g. CMAKE_CXX_COMPILER=clang++-14);
# everything is instrumented for libFuzzer, ASan and UBSan. bench/fuzz_all builds and runs them.
option(SCENEBOT_FUZZ "Build the libFuzzer targets (clang only)" OFF)
option(SCENEBOT_BUILD_TESTS "Build the tests" ON)
option(SCENEBOT_BUILD_BENCH "Build the benchmarks" ON)
if(NOT SCENEBOT_WITH_FASTDDS AND NOT SCENEBOT_WITH_CYCLONEDDS)
  message(FATAL_ERROR "enable at least one DDS backend (SCENEBOT_WITH_FASTDDS, SCENEBOT_WITH_CYCLONEDDS)")
endif()

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

# One warnings setting for the whole tree. Vendor-generated sources opt out (idl/CMakeLists.txt).
add_compile_options(-Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Werror)
if(SCENEBOT_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "SCENEBOT_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++-14 "
                        "-DCMAKE_C_COMPILER=clang-14, not ${CMAKE_CXX_COMPILER_ID}")
  endif()
  if(SCENEBOT_SANITIZE)
    message(FATAL_ERROR "SCENEBOT_FUZZ brings its own sanitizers: leave SCENEBOT_SANITIZE OFF")
  endif()
  # Only the fuzz targets link libFuzzer's main (tests/fuzz/CMakeLists.txt adds -fsanitize=fuzzer).
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
elseif(SCENEBOT_SANITIZE STREQUAL "thread")
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
elseif(SCENEBOT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(SCENEBOT_SANITIZE AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # GCC 12 sees uninitialised reads inside <regex> once the sanitizers instrument it (a false positive
  # its documentation warns of); the warning stays, as a warning, in sanitizer builds only.
  add_compile_options(-Wno-error=maybe-uninitialized)
endif()

# --- dependencies (all from Debian 12; scripts/setup.sh installs them) --------------------------
find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Python3 REQUIRED COMPONENTS Interpreter)
if(SCENEBOT_WITH_FASTDDS)
  find_package(fastcdr REQUIRED)
  find_package(fastrtps 2.9 REQUIRED)
  find_program(FASTDDSGEN fastddsgen REQUIRED)
endif()
if(SCENEBOT_WITH_CYCLONEDDS)
  find_package(CycloneDDS 0.10 REQUIRED)
  find_program(IDLC idlc REQUIRED)
endif()
find_package(mujoco REQUIRED)

include(CTest)

add_subdirectory(idl)
add_subdirectory(common)
add_subdirectory(robot_service)
add_subdirectory(sim_service)
add_subdirectory(services)
add_subdirectory(trainer)
add_subdirectory(deploy)
if(SCENEBOT_BUILD_TESTS AND BUILD_TESTING)
  add_subdirectory(tests)  # with tests/fuzz
elseif(SCENEBOT_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(SCENEBOT_BUILD_BENCH)
  add_subdirectory(bench)
endif()
