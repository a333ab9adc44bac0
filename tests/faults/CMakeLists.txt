# Fault injection (issue #9): the transport's fault layer, and faults on the wire between real
# service processes over loopback DDS. Every case that opens DDS gets its own domain id.
# README.md's table "fault -> guaranteed behaviour -> test" names these tests.

# faults.FaultPlan.*: the SCENEBOT_FAULTS syntax (no DDS). faults.layer.*: the layer's rates counted
# at a reader, writer on either vendor.
add_executable(fault_layer_test fault_layer_test.cpp)
target_link_libraries(fault_layer_test PRIVATE scenebot::common GTest::gtest_main)
set_target_properties(fault_layer_test PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin/tests)
gtest_discover_tests(fault_layer_test TEST_PREFIX "faults." TEST_FILTER "FaultPlan.*" DISCOVERY_TIMEOUT 30
                     PROPERTIES LABELS unit)
if(TARGET scenebot-unit-tests)
  add_dependencies(scenebot-unit-tests fault_layer_test)  # the sanitizer build runs the `unit` label
endif()
foreach(vendor fastdds cyclonedds)
  if((vendor STREQUAL "fastdds" AND NOT SCENEBOT_WITH_FASTDDS) OR (vendor STREQUAL "cyclonedds" AND NOT SCENEBOT_WITH_CYCLONEDDS))
    continue()
  endif()
  scenebot_test_cases(layer_cases ${CMAKE_CURRENT_SOURCE_DIR}/fault_layer_test.cpp FaultLayer)
  foreach(case ${layer_cases})
    scenebot_next_domain(domain)
    set(name faults.layer.${case}.${vendor})
    add_test(NAME ${name} COMMAND fault_layer_test --gtest_filter=FaultLayer.${case})
    set_tests_properties(${name} PROPERTIES ENVIRONMENT "SCENEBOT_TEST_DOMAIN=${domain};SCENEBOT_TEST_DDS=${vendor}"
                         LABELS "dds;integration;faults" TIMEOUT 120)
  endforeach()
endforeach()

# faults.StateFusionClock.*, faults.LioEstimatorClock.*: clock jumps in the two estimators on the
# LowState tick's clock, in process.
add_executable(estimator_clock_test estimator_clock_test.cpp)
target_link_libraries(estimator_clock_test PRIVATE scenebot::odometry scenebot_state_fusion GTest::gtest_main)
set_target_properties(estimator_clock_test PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin/tests)
gtest_discover_tests(estimator_clock_test TEST_PREFIX "faults." DISCOVERY_TIMEOUT 30 PROPERTIES LABELS unit)
if(TARGET scenebot-unit-tests)
  add_dependencies(scenebot-unit-tests estimator_clock_test)
endif()

if(NOT SCENEBOT_WITH_CYCLONEDDS)
  return()  # the process tests below run their services on Cyclone DDS
endif()

# faults.wire.*: scenebot-sim + scenebot-robot + the test (as the policy and the recorder of every
# LowCmd), faults on rt/lowstate, rt/lowcmd and the targets, bad CRC, bad values. RUN_SERIAL (as
# robot.wire.*): no timing is asserted, but a starved bridge damps ("lowstate lost") and each trip
# costs a 2 s ramp to re-arm.
add_executable(wire_faults_test wire_faults_test.cpp)
target_link_libraries(wire_faults_test PRIVATE scenebot::robot GTest::gtest_main scenebot_test_support)
target_include_directories(wire_faults_test PRIVATE ${CMAKE_SOURCE_DIR}/tests)
set_target_properties(wire_faults_test PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin/tests)
add_dependencies(wire_faults_test scenebot-robot scenebot-sim)
scenebot_test_cases(wire_cases ${CMAKE_CURRENT_SOURCE_DIR}/wire_faults_test.cpp WireFaults)
foreach(case ${wire_cases})
  scenebot_next_domain(domain)
  add_test(NAME faults.wire.${case} COMMAND wire_faults_test --gtest_filter=WireFaults.${case})
  set_tests_properties(faults.wire.${case} PROPERTIES ENVIRONMENT "SCENEBOT_TEST_DOMAIN=${domain}"
                       LABELS "dds;integration;faults" TIMEOUT 180 RUN_SERIAL TRUE)
endforeach()
# the fault layer in a Fast DDS service process: the bridge on Fast DDS, its rt/lowcmd faulted
if(SCENEBOT_WITH_FASTDDS)
  scenebot_next_domain(domain)
  set(name faults.wire.LowCmdDroppedDuplicatedDelayedReorderedStaysSafe.robot_fastdds)
  add_test(NAME ${name} COMMAND wire_faults_test --gtest_filter=WireFaults.LowCmdDroppedDuplicatedDelayedReorderedStaysSafe)
  set_tests_properties(${name} PROPERTIES ENVIRONMENT "SCENEBOT_TEST_DOMAIN=${domain};SCENEBOT_TEST_ROBOT_DDS=fastdds"
                       LABELS "dds;integration;faults" TIMEOUT 180 RUN_SERIAL TRUE)
endif()

# faults.ClockJumps: scenebot-robot + scenebot-fusion + scenebot-policy, the test as the robot's
# hardware, the odometry and the reference streamer, with the LowState tick and the reference's
# stamps jumping.
add_executable(clock_jump_test clock_jump_test.cpp)
target_link_libraries(clock_jump_test PRIVATE scenebot::robot GTest::gtest_main scenebot_test_support)
target_include_directories(clock_jump_test PRIVATE ${CMAKE_SOURCE_DIR}/tests)
target_compile_definitions(clock_jump_test PRIVATE SCENEBOT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
set_target_properties(clock_jump_test PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin/tests)
add_dependencies(clock_jump_test scenebot-robot scenebot-fusion scenebot-policy)
scenebot_next_domain(domain)
add_test(NAME faults.ClockJumpsFusionFollowsNewClockCommandsStaySafe
         COMMAND clock_jump_test --gtest_filter=ClockJumps.FusionFollowsTheNewClockPolicyIgnoresReferenceStampsCommandsStaySafe)
set_tests_properties(faults.ClockJumpsFusionFollowsNewClockCommandsStaySafe PROPERTIES
                     ENVIRONMENT "SCENEBOT_TEST_DOMAIN=${domain}" LABELS "dds;integration;faults" TIMEOUT 180)

# faults.RestartsEveryServiceUnderTheLauncher: the six-service loop of tests/e2e under scenebot-launch,
# each service SIGKILLed in turn. RUN_SERIAL: six services with the LiDAR fill both cores of the
# development machine (as e2e.DeployLoop).
add_executable(restart_test restart_test.cpp)
target_link_libraries(restart_test PRIVATE scenebot::robot GTest::gtest_main scenebot_test_support)
target_include_directories(restart_test PRIVATE ${CMAKE_SOURCE_DIR}/tests)
target_compile_definitions(restart_test PRIVATE SCENEBOT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
set_target_properties(restart_test PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin/tests)
add_dependencies(restart_test scenebot-launch scenebot-sim scenebot-robot scenebot-odometry scenebot-fusion
                 scenebot-reference scenebot-policy)
scenebot_next_domain(domain)
add_test(NAME faults.RestartsEveryServiceUnderTheLauncher
         COMMAND restart_test --gtest_filter=Restarts.LauncherRestartsEveryKilledServiceAndSamplesFlowAgain)
set_tests_properties(faults.RestartsEveryServiceUnderTheLauncher PROPERTIES
                     ENVIRONMENT "SCENEBOT_TEST_DOMAIN=${domain}" LABELS "e2e;dds;faults" TIMEOUT 400 RUN_SERIAL TRUE)
