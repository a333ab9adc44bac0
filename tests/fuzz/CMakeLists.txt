# Fuzz targets: one per decoder, each an LLVMFuzzerTestOneInput in fuzz_<name>.cpp with its seed
# corpus in corpus/<name>/ (small files made from real examples; every past finding is one of them).
#
# SCENEBOT_FUZZ=ON (clang): libFuzzer binaries bin/fuzz/fuzz_<name>; bench/fuzz_all builds and runs
# them. Otherwise: fuzz_<name>_replay, the same harness under replay_main.cpp, which ctest runs once
# over the corpus (label `unit`, so the ASan + UBSan stage of scripts/test_sanitizers.sh runs it too).

# scenebot_fuzz_target(<name> [SOURCES ...] LIBS ...): fuzz_<name>.cpp (and SOURCES) over corpus/<name>/.
function(scenebot_fuzz_target name)
  cmake_parse_arguments(F "" "" "SOURCES;LIBS" ${ARGN})
  set(corpus ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  if(SCENEBOT_FUZZ)
    set(target fuzz_${name})
    add_executable(${target} fuzz_${name}.cpp ${F_SOURCES})
    target_link_options(${target} PRIVATE -fsanitize=fuzzer)
    set_target_properties(${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin/fuzz)
    set(command ${target} -runs=0 ${corpus})
  else()
    set(target fuzz_${name}_replay)
    add_executable(${target} fuzz_${name}.cpp ${F_SOURCES} replay_main.cpp)
    set_target_properties(${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin/tests)
    set(command ${target} ${corpus})
  endif()
  target_link_libraries(${target} PRIVATE ${F_LIBS})
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  add_test(NAME fuzz.${name}.corpus COMMAND ${command})
  set_tests_properties(fuzz.${name}.corpus PROPERTIES LABELS "unit;fuzz" TIMEOUT 300)
  if(COMMAND scenebot_unit_target)
    scenebot_unit_target(${target})
  endif()
  set_property(GLOBAL APPEND PROPERTY SCENEBOT_FUZZ_TARGETS ${target})
endfunction()

scenebot_fuzz_target(text_parsers LIBS scenebot::common)
scenebot_fuzz_target(npy LIBS scenebot::common)
scenebot_fuzz_target(npz LIBS scenebot::common)
scenebot_fuzz_target(omomo_pt LIBS scenebot::common)
scenebot_fuzz_target(policy LIBS scenebot::common)
if(SCENEBOT_WITH_FASTDDS AND SCENEBOT_WITH_CYCLONEDDS)  # it decodes with both vendors
  scenebot_fuzz_target(wire SOURCES wire_codecs_fastdds.cpp wire_codecs_cyclonedds.cpp
                       LIBS scenebot::robot fastrtps fastcdr CycloneDDS::ddsc)
endif()
scenebot_fuzz_target(yaml_config LIBS scenebot::robot scenebot::odometry scenebot::trainer scenebot_launch_file)
scenebot_fuzz_target(scene_folder LIBS scenebot::trainer scenebot::sim)

# The binary seeds (npy, npz, policy, wire), written by the project's own writers; built on request.
if(SCENEBOT_WITH_FASTDDS)
  add_executable(scenebot-fuzz-seeds EXCLUDE_FROM_ALL make_seeds.cpp wire_codecs_fastdds.cpp)
  target_link_libraries(scenebot-fuzz-seeds PRIVATE scenebot::robot fastrtps fastcdr)
  set_target_properties(scenebot-fuzz-seeds PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin/tests)
endif()

get_property(fuzz_targets GLOBAL PROPERTY SCENEBOT_FUZZ_TARGETS)
add_custom_target(scenebot-fuzz-targets)
add_dependencies(scenebot-fuzz-targets ${fuzz_targets})
