# Tests: unit tests (gtest), loopback-DDS integration tests between processes, end-to-end tests.
# Every DDS test gets its own domain id (SCENEBOT_TEST_DOMAIN), so `ctest -j` runs them in parallel.
find_package(GTest REQUIRED)

add_library(scenebot_test_support STATIC support/process.cpp support/netns.cpp)
target_include_directories(scenebot_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

set_property(GLOBAL PROPERTY SCENEBOT_NEXT_DOMAIN 10)
# scenebot_loop_variant(<variant> <vendor var> <security var>): "cyclonedds_security" -> cyclonedds, 1;
# "fastdds" -> fastdds, 0 (the loop tests' variants).
function(scenebot_loop_variant variant vendor_var security_var)
  string(REPLACE "_security" "" vendor ${variant})
  set(security 0)
  if(variant MATCHES "_security$")
    set(security 1)
  endif()
  set(${vendor_var} ${vendor} PARENT_SCOPE)
  set(${security_var} ${security} PARENT_SCOPE)
endfunction()

# scenebot_next_domain(<var>): a fresh DDS domain id for one test.
function(scenebot_next_domain var)
  get_property(d GLOBAL PROPERTY SCENEBOT_NEXT_DOMAIN)
  math(EXPR next "${d} + 1")
  set_property(GLOBAL PROPERTY SCENEBOT_NEXT_DOMAIN ${next})
  set(${var} ${d} PARENT_SCOPE)
endfunction()

# scenebot_test_cases(<var> <source> <fixture>): the names of every TEST(<fixture>, name) in
# <source>, for binaries registered one ctest test per case (each with its own domain): read from the
# file, so a case added there is run (a hand-kept list had left three out); cmake reconfigures when
# the file changes.
function(scenebot_test_cases var source fixture)
  file(STRINGS ${source} lines REGEX "^TEST\\(${fixture}, ")
  list(TRANSFORM lines REPLACE "^TEST\\(${fixture}, ([A-Za-z0-9_]+)\\).*$" "\\1")
  if(NOT lines)
    message(FATAL_ERROR "${source}: no TEST(${fixture}, ...) found")
  endif()
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${source})
  set(${var} ${lines} PARENT_SCOPE)
endfunction()

# scenebot_unit_target(<target>...): binaries the `unit`-labelled tests need, built by the target
# `scenebot-unit-tests` (what scripts/test_sanitizers.sh builds under ASan + UBSan).
set_property(GLOBAL PROPERTY SCENEBOT_UNIT_TARGETS "")
function(scenebot_unit_target)
  set_property(GLOBAL APPEND PROPERTY SCENEBOT_UNIT_TARGETS ${ARGN})
endfunction()

# scenebot_gtest(<target> SOURCES ... LIBS ... [FILTER gtest-filter] [TORCH] [LABELS extra...]): one gtest
# binary, each case discovered as a ctest test labelled `unit` and LABELS (FILTER leaves out helper
# cases that only child processes run). TORCH: it needs libtorch or a binary linking it; such tests are
# also labelled `torch` and stay out of `scenebot-unit-tests`, because libtorch's headers would double
# the sanitizer build. The label `transport` marks what the TSan stage runs (scripts/test_sanitizers.sh).
function(scenebot_gtest target)
  cmake_parse_arguments(T "TORCH" "FILTER" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${target} ${T_SOURCES})
  target_link_libraries(${target} PRIVATE ${T_LIBS} GTest::gtest_main scenebot_test_support)
  set_target_properties(${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin/tests)
  set(labels unit ${T_LABELS})
  if(T_TORCH)
    list(APPEND labels torch)
  else()
    scenebot_unit_target(${target})
  endif()
  if(T_FILTER)
    gtest_discover_tests(${target} DISCOVERY_TIMEOUT 30 TEST_FILTER ${T_FILTER})
  else()
    gtest_discover_tests(${target} DISCOVERY_TIMEOUT 30)
  endif()
  # The labels go on after discovery: gtest_discover_tests' PROPERTIES cannot carry a list (CMake 3.25).
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/${target}_labels.cmake
       "if(DEFINED ${target}_TESTS)\n  set_tests_properties(\${${target}_TESTS} PROPERTIES LABELS \"${labels}\")\nendif()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${CMAKE_CURRENT_BINARY_DIR}/${target}_labels.cmake)
endfunction()

# --- transport -------------------------------------------------------------------------------
add_executable(scenebot-dds-probe transport/dds_probe.cpp)
target_link_libraries(scenebot-dds-probe PRIVATE scenebot::common CLI11::CLI11)
set_target_properties(scenebot-dds-probe PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin/tests)

add_executable(transport_interop_test transport/interop_test.cpp)
target_link_libraries(transport_interop_test PRIVATE GTest::gtest_main scenebot_test_support)
set_target_properties(transport_interop_test PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin/tests)
add_dependencies(transport_interop_test scenebot-dds-probe)
set(vendor_pairs fastdds_to_fastdds cyclonedds_to_cyclonedds fastdds_to_cyclonedds cyclonedds_to_fastdds)
foreach(case EveryTypeRoundTripsFieldForField LateJoinerGetsTenOfTenLatched PointCloudStreamLosesNothing)
  foreach(pair ${vendor_pairs})
    if((NOT SCENEBOT_WITH_FASTDDS AND pair MATCHES "fastdds") OR (NOT SCENEBOT_WITH_CYCLONEDDS AND pair MATCHES "cyclonedds"))
      continue()
    endif()
    scenebot_next_domain(domain)
    add_test(NAME transport.${case}.${pair}
             COMMAND transport_interop_test --gtest_filter=Vendors/Interop.${case}/${pair})
    set_tests_properties(transport.${case}.${pair} PROPERTIES
      ENVIRONMENT "SCENEBOT_TEST_DOMAIN=${domain}" LABELS "dds;integration;transport" TIMEOUT 120)
  endforeach()
endforeach()

scenebot_gtest(transport_unit_test SOURCES transport/transport_unit_test.cpp LIBS scenebot::common LABELS transport)
# wire_decode_test: the Fast DDS decoder of every wire type against malformed samples (fuzz_wire's findings)
if(SCENEBOT_WITH_FASTDDS)
  scenebot_gtest(wire_decode_test SOURCES transport/wire_decode_test.cpp LIBS scenebot::common fastrtps fastcdr)
endif()
scenebot_gtest(crc_test SOURCES robot/crc_test.cpp LIBS scenebot::common)

# --- the G1 model ------------------------------------------------------------------------------
scenebot_gtest(g1_model_test SOURCES common/g1_model_test.cpp LIBS scenebot::sim)
target_compile_definitions(g1_model_test PRIVATE SCENEBOT_ASSET_DIR="${CMAKE_SOURCE_DIR}/common/assets")

# --- motion formats ----------------------------------------------------------------------------
scenebot_gtest(motion_formats_test SOURCES motion/formats_test.cpp LIBS scenebot::common)
scenebot_gtest(label_track_test SOURCES motion/label_track_test.cpp LIBS scenebot::common)
scenebot_gtest(reference_file_test SOURCES motion/reference_file_test.cpp LIBS scenebot::common)
target_compile_definitions(motion_formats_test PRIVATE SCENEBOT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")  # corpus findings

# --- retargeting ---------------------------------------------------------------------------------
scenebot_gtest(retarget_synthetic_test SOURCES retarget/retarget_synthetic_test.cpp LIBS scenebot::trainer)
scenebot_gtest(retarget_data_test SOURCES retarget/retarget_data_test.cpp LIBS scenebot::trainer)
scenebot_gtest(retarget_cli_test SOURCES retarget/retarget_cli_test.cpp LIBS scenebot::common TORCH)  # runs `scenebot`
add_dependencies(retarget_cli_test scenebot)

# --- simulation service ------------------------------------------------------------------------
# sim.SimRobot.*: the simulated G1 in process. sim.wire.*: scenebot-sim as a separate process over
# loopback DDS, once per vendor pair (the service on one vendor, the test on the other).
add_executable(sim_service_test sim/sim_service_test.cpp)
target_link_libraries(sim_service_test PRIVATE scenebot::sim GTest::gtest_main scenebot_test_support)
set_target_properties(sim_service_test PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin/tests)
add_dependencies(sim_service_test scenebot-sim)
gtest_discover_tests(sim_service_test TEST_PREFIX "sim." TEST_FILTER "SimRobot.*" DISCOVERY_TIMEOUT 30
                     PROPERTIES LABELS unit)
scenebot_unit_target(sim_service_test)
if(SCENEBOT_WITH_FASTDDS AND SCENEBOT_WITH_CYCLONEDDS)
  foreach(pair "cyclonedds;fastdds" "fastdds;cyclonedds")
    list(GET pair 0 sim_vendor)
    list(GET pair 1 test_vendor)
    foreach(case TracksCommandAndDropsBadCrc LockstepAdvancesOneStepPerCommand LidarScansArriveAtTenHz)
      scenebot_next_domain(domain)
      set(name sim.wire.${case}.sim_${sim_vendor}_test_${test_vendor})
      add_test(NAME ${name} COMMAND sim_service_test --gtest_filter=SimServiceWire.${case})
      set_tests_properties(${name} PROPERTIES
        ENVIRONMENT "SCENEBOT_TEST_DOMAIN=${domain};SCENEBOT_TEST_SIM_DDS=${sim_vendor};SCENEBOT_TEST_PEER_DDS=${test_vendor}"
        LABELS "dds;integration" TIMEOUT 120)
    endforeach()
  endforeach()
endif()

# --- scene reconstruction ----------------------------------------------------------------------
find_package(nlohmann_json 3 REQUIRED)
scenebot_gtest(scene_test SOURCES scene/scene_test.cpp LIBS scenebot::trainer nlohmann_json::nlohmann_json)
# scene_stages_test: each stage of the reconstruction alone (trainer/scene/stages.hpp, private to the library)
scenebot_gtest(scene_stages_test SOURCES scene/stages_test.cpp LIBS scenebot::trainer)
target_include_directories(scene_stages_test PRIVATE ${CMAKE_SOURCE_DIR}/trainer/scene)
target_compile_definitions(scene_test PRIVATE SCENEBOT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
# reference_check_test: scenebot check (balance and the labels' reach) on the generated sit and edits of it;
# the case that runs the `scenebot` command (it links libtorch) is its own binary, out of the ASan stage
scenebot_gtest(reference_check_test SOURCES scene/reference_check_test.cpp LIBS scenebot::trainer
               FILTER "-ReferenceCheck.TheCommand*")
scenebot_gtest(reference_check_cli_test SOURCES scene/reference_check_test.cpp LIBS scenebot::trainer TORCH
               FILTER "ReferenceCheck.TheCommand*")
add_dependencies(reference_check_cli_test scenebot)
# scene_folder_test: object_trajectory.csv against rows the magic force cannot use (fuzz_scene_folder's findings)
scenebot_gtest(scene_folder_test SOURCES scene/scene_folder_test.cpp LIBS scenebot::sim)

# --- pictures ------------------------------------------------------------------------------------
scenebot_gtest(image_test SOURCES core/image_test.cpp LIBS scenebot::common)
scenebot_gtest(child_process_test SOURCES core/child_process_test.cpp LIBS scenebot::common)
scenebot_gtest(render_test SOURCES sim/render_test.cpp LIBS scenebot::sim FILTER -RenderNoEgl.Child)

# --- controller interface ------------------------------------------------------------------------
scenebot_gtest(contact_labels_test SOURCES control/contact_labels_test.cpp LIBS scenebot::common)
scenebot_gtest(observation_test SOURCES control/observation_test.cpp LIBS scenebot::common)
scenebot_gtest(tracking_env_test SOURCES sim/tracking_env_test.cpp LIBS scenebot::sim)
scenebot_gtest(tracking_mpc_test SOURCES sim/tracking_mpc_test.cpp LIBS scenebot::sim)
scenebot_gtest(ray_caster_test SOURCES sim/ray_caster_test.cpp LIBS scenebot::sim)

# --- robot bridge --------------------------------------------------------------------------------
# robot_safety_test: the SafetyController and the wire helpers in process. robot.wire.*: scenebot-robot
# (on either vendor) between scenebot-sim and the test (both Cyclone DDS), three processes over loopback
# DDS. RUN_SERIAL: it asserts the watchdog's 60 ms damping bound (docs/ROBOT_SERVICE.md), which a
# saturated 2-core machine can miss.
scenebot_gtest(robot_safety_test SOURCES robot/safety_test.cpp LIBS scenebot::robot)
add_executable(robot_service_test robot/robot_service_test.cpp)
target_link_libraries(robot_service_test PRIVATE scenebot::robot GTest::gtest_main scenebot_test_support)
set_target_properties(robot_service_test PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin/tests)
add_dependencies(robot_service_test scenebot-robot scenebot-sim)
foreach(robot_vendor cyclonedds fastdds)
  if((robot_vendor STREQUAL "fastdds" AND NOT SCENEBOT_WITH_FASTDDS) OR NOT SCENEBOT_WITH_CYCLONEDDS)
    continue()
  endif()
  scenebot_next_domain(domain)
  set(name robot.wire.HoldsDampsWithinWatchdogAndNeverSendsNonFinite.robot_${robot_vendor})
  add_test(NAME ${name}
           COMMAND robot_service_test --gtest_filter=RobotServiceWire.HoldsDampsWithinWatchdogAndNeverSendsNonFinite)
  set_tests_properties(${name} PROPERTIES
    ENVIRONMENT "SCENEBOT_TEST_DOMAIN=${domain};SCENEBOT_TEST_ROBOT_DDS=${robot_vendor}"
    LABELS "dds;integration" TIMEOUT 120 RUN_SERIAL TRUE)
endforeach()
# The robot-side binary links no MuJoCo, PCL or libtorch (DESIGN.md "Layout").
add_test(NAME robot.LinksNoMujocoPclOrTorch
         COMMAND sh -c "out=$(ldd \"$1\") && ! printf '%s\\n' \"$out\" | grep -iE 'mujoco|libpcl|torch|libGL|libEGL'"
                 sh $<TARGET_FILE:scenebot-robot>)
set_tests_properties(robot.LinksNoMujocoPclOrTorch PROPERTIES LABELS unit)
scenebot_unit_target(scenebot-robot)
# The simulation service links the simulated robot (sim_service/robot/) alone: no renderer (GL, EGL),
# no libtorch, and no symbol of the training environment's classes.
add_test(NAME sim.ServiceLinksNoRendererEnvOrTorch
         COMMAND sh -c "out=$(ldd \"$1\") && ! printf '%s\\n' \"$out\" | grep -iE 'libpcl|torch|libGL|libEGL' && syms=$(nm -C --defined-only \"$1\") && ! printf '%s\\n' \"$syms\" | grep -E -m 3 'scenebot::(rl|scene|retarget)::|sim::(TrackingEnv|VectorEnv|TrackingMpc|OffscreenRenderer)'"
                 sh $<TARGET_FILE:scenebot-sim>)
set_tests_properties(sim.ServiceLinksNoRendererEnvOrTorch PROPERTIES LABELS unit)
scenebot_unit_target(scenebot-sim)

# --- trainer (issue #6) -----------------------------------------------------------------------------
scenebot_gtest(policy_file_test SOURCES control/policy_file_test.cpp LIBS scenebot::common)
find_package(Torch REQUIRED)
scenebot_gtest(ppo_test SOURCES rl/ppo_test.cpp LIBS scenebot::learner ${TORCH_LIBRARIES} TORCH)
target_include_directories(ppo_test PRIVATE ${CMAKE_SOURCE_DIR}/trainer/rl)
# train_cli_test: `scenebot train` and `scenebot-worker` processes (the worker case over loopback DDS).
add_executable(train_cli_test rl/train_cli_test.cpp)
target_link_libraries(train_cli_test PRIVATE scenebot::common GTest::gtest_main scenebot_test_support)
set_target_properties(train_cli_test PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin/tests)
target_compile_definitions(train_cli_test PRIVATE SCENEBOT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")  # the committed stand run
add_dependencies(train_cli_test scenebot scenebot-worker)
scenebot_test_cases(train_cases ${CMAKE_CURRENT_SOURCE_DIR}/rl/train_cli_test.cpp TrainCli)
foreach(case ${train_cases})
  scenebot_next_domain(domain)
  add_test(NAME train.${case} COMMAND train_cli_test --gtest_filter=TrainCli.${case})
  set_tests_properties(train.${case} PROPERTIES ENVIRONMENT "SCENEBOT_TEST_DOMAIN=${domain}" LABELS "integration" TIMEOUT 900)
endforeach()

# eval_report_test: the HTML report, and headless Chromium reading it
scenebot_gtest(eval_report_test SOURCES rl/eval_report_test.cpp LIBS scenebot::trainer)
# eval_test: the evaluation suite, tables and plots in-process; `scenebot eval` and `scenebot render`.
add_executable(eval_test rl/eval_test.cpp)
target_link_libraries(eval_test PRIVATE scenebot::trainer GTest::gtest_main scenebot_test_support)
set_target_properties(eval_test PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin/tests)
target_compile_definitions(eval_test PRIVATE SCENEBOT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(eval_test scenebot)
add_dependencies(eval_test scenebot-launch scenebot-sim scenebot-robot scenebot-odometry scenebot-fusion scenebot-reference
                 scenebot-policy)
scenebot_test_cases(eval_cases ${CMAKE_CURRENT_SOURCE_DIR}/rl/eval_test.cpp Eval)
foreach(case ${eval_cases})
  scenebot_next_domain(domain)
  add_test(NAME eval.${case} COMMAND eval_test --gtest_filter=Eval.${case})
  set_tests_properties(eval.${case} PROPERTIES ENVIRONMENT "SCENEBOT_TEST_DOMAIN=${domain}" LABELS "integration" TIMEOUT 600)
endforeach()

# --- deployment services (issue #7) ------------------------------------------------------------------
scenebot_gtest(services_unit_test SOURCES services/services_unit_test.cpp
               LIBS scenebot_state_fusion scenebot_reference_streamer scenebot_policy_runner)
scenebot_gtest(policy_step_test SOURCES services/policy_step_test.cpp LIBS scenebot_policy_runner)
target_compile_definitions(policy_step_test PRIVATE SCENEBOT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
scenebot_gtest(services_cli_test SOURCES services/services_cli_test.cpp LIBS scenebot::common)
target_compile_definitions(services_cli_test PRIVATE SCENEBOT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(services_cli_test scenebot-policy scenebot-launch scenebot-reference)
# service_lifecycle_test: the seven service binaries' shared skeleton (transport/service.hpp): heartbeat
# lifecycle, SIGTERM, exit code 2 on a bad config; one at a time on its own domain.
add_executable(service_lifecycle_test services/service_lifecycle_test.cpp)
target_link_libraries(service_lifecycle_test PRIVATE scenebot::common GTest::gtest_main scenebot_test_support)
set_target_properties(service_lifecycle_test PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin/tests)
target_compile_definitions(service_lifecycle_test PRIVATE SCENEBOT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(service_lifecycle_test scenebot-fusion scenebot-odometry scenebot-reference scenebot-policy scenebot-robot
                 scenebot-sim scenebot-worker)
scenebot_test_cases(lifecycle_cases ${CMAKE_CURRENT_SOURCE_DIR}/services/service_lifecycle_test.cpp ServiceLifecycle)
foreach(case ${lifecycle_cases})
  scenebot_next_domain(domain)
  add_test(NAME services.lifecycle.${case} COMMAND service_lifecycle_test --gtest_filter=ServiceLifecycle.${case})
  set_tests_properties(services.lifecycle.${case} PROPERTIES ENVIRONMENT "SCENEBOT_TEST_DOMAIN=${domain}"
                       LABELS "dds;integration" TIMEOUT 300)
endforeach()
# reference_file_cli_test: `scenebot reference-file` rewrites the committed deploy/motions/*.reference.csv
# byte for byte (they are current), and scenebot-reference streams what `scenebot reconstruct` wrote.
scenebot_gtest(reference_file_cli_test SOURCES services/reference_file_cli_test.cpp LIBS scenebot::common TORCH)
target_compile_definitions(reference_file_cli_test PRIVATE SCENEBOT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(reference_file_cli_test scenebot scenebot-reference)
# The laptop services link common (and MRPT where they need it), no training or simulation code
# (DESIGN.md "Layout"): no MuJoCo, PCL, libtorch or GL library (ldd), and no symbol of the trainer's
# or the simulator's namespaces (nm: a static library leaves no trace in ldd).
set(links_check "out=$(ldd \"$1\") && ! printf '%s\\n' \"$out\" | grep -iE 'mujoco|libpcl|torch|libGL|libEGL'"
                " && syms=$(nm -C --defined-only \"$1\")"
                " && ! printf '%s\\n' \"$syms\" | grep -E -m 3 'scenebot::(rl|sim|scene|retarget)::'")
string(CONCAT links_check ${links_check})
foreach(service reference fusion odometry policy)
  add_test(NAME services.LinksNoTrainerMujocoPclOrTorch.scenebot-${service}
           COMMAND sh -c "${links_check}" sh $<TARGET_FILE:scenebot-${service}>)
  set_tests_properties(services.LinksNoTrainerMujocoPclOrTorch.scenebot-${service} PROPERTIES LABELS unit)
  scenebot_unit_target(scenebot-${service})
endforeach()

# --- configuration files: every YAML reader against non-configurations (fuzz_yaml_config's findings) --
scenebot_gtest(config_files_test SOURCES core/config_files_test.cpp
               LIBS scenebot::robot scenebot::odometry scenebot::trainer scenebot_launch_file)
target_compile_definitions(config_files_test PRIVATE SCENEBOT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

# --- odometry (issue #7) ---------------------------------------------------------------------------
# odometry_test: scenebot_odometry in process: config errors, the G1 sensor frames against MuJoCo, the
# voxel map against brute force, and the accuracy on a synthetic 30 s walk onto a platform
# (odometry/walk_sequence.hpp: the sim's LiDAR pattern and ray caster, exact ground truth).
scenebot_gtest(odometry_test SOURCES odometry/lio_estimator_test.cpp odometry/walk_sequence.cpp
               LIBS scenebot::odometry scenebot::sim)
# odometry_wire_test: scenebot-odometry as a process: its command line, and odometry.wire.*: between
# scenebot-sim (Cyclone DDS, band on, real time, a yard scene) and this test over loopback DDS, the odometry on
# either vendor, counting Odometry_ samples and comparing them with the sim's ground truth.
add_executable(odometry_wire_test odometry/odometry_wire_test.cpp odometry/walk_sequence.cpp)
target_link_libraries(odometry_wire_test PRIVATE scenebot::odometry scenebot::sim GTest::gtest_main scenebot_test_support)
set_target_properties(odometry_wire_test PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin/tests)
add_dependencies(odometry_wire_test scenebot-odometry scenebot-sim)
gtest_discover_tests(odometry_wire_test TEST_PREFIX "odometry." TEST_FILTER "OdometryCli.*" DISCOVERY_TIMEOUT 30
                     PROPERTIES LABELS unit)
scenebot_unit_target(odometry_wire_test)
foreach(odom_vendor cyclonedds fastdds)
  if(NOT SCENEBOT_WITH_CYCLONEDDS OR (odom_vendor STREQUAL "fastdds" AND NOT SCENEBOT_WITH_FASTDDS))
    continue()
  endif()
  scenebot_next_domain(domain)
  set(name odometry.wire.TracksTheStandingSimAndCountsItsSamples.odometry_${odom_vendor})
  add_test(NAME ${name} COMMAND odometry_wire_test --gtest_filter=OdometryWire.TracksTheStandingSimAndCountsItsSamples)
  set_tests_properties(${name} PROPERTIES
    ENVIRONMENT "SCENEBOT_TEST_DOMAIN=${domain};SCENEBOT_TEST_ODOM_DDS=${odom_vendor}" LABELS "dds;integration" TIMEOUT 120)
endforeach()
target_compile_definitions(odometry_wire_test PRIVATE SCENEBOT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

# --- the deployment loop end to end (issue #7): six services under scenebot-launch, loopback DDS.
# RUN_SERIAL: it asserts the watchdog's damping bound on a 2-core machine.
add_executable(deploy_loop_test e2e/deploy_loop_test.cpp)
target_link_libraries(deploy_loop_test PRIVATE scenebot::common GTest::gtest_main scenebot_test_support)
target_compile_definitions(deploy_loop_test PRIVATE SCENEBOT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
set_target_properties(deploy_loop_test PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin/tests)
add_dependencies(deploy_loop_test scenebot-launch scenebot-sim scenebot-robot scenebot-odometry scenebot-fusion
                 scenebot-reference scenebot-policy)
scenebot_next_domain(domain)
add_test(NAME e2e.DeployLoop COMMAND deploy_loop_test)
set_tests_properties(e2e.DeployLoop PROPERTIES ENVIRONMENT "SCENEBOT_TEST_DOMAIN=${domain}" LABELS "e2e;dds" TIMEOUT 300 RUN_SERIAL TRUE)

# --- the operator's transport and teleop (issue #23) ------------------------------------------------
# transport_precedence_test: config::choose_transport's rule (flag, environment, file, default), in process.
scenebot_gtest(transport_precedence_test SOURCES core/transport_precedence_test.cpp LIBS scenebot::common scenebot_launch_file)
# teleop_test: the teleop's reading of the bridge's heartbeat and its confirmations (CommandTracker), in process.
scenebot_gtest(teleop_test SOURCES deploy/teleop_test.cpp LIBS scenebot_teleop)

# transport.cli.<binary>: every binary as a process with the file's, the environment's and the flags'
# transport; three domains of its own each (A file, A+1 environment, A+2 flags).
add_executable(transport_cli_test deploy/transport_cli_test.cpp)
target_link_libraries(transport_cli_test PRIVATE GTest::gtest_main scenebot_test_support)
target_compile_definitions(transport_cli_test PRIVATE SCENEBOT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
set_target_properties(transport_cli_test PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin/tests)
add_dependencies(transport_cli_test scenebot scenebot-launch scenebot-sim scenebot-robot scenebot-odometry scenebot-fusion
                 scenebot-reference scenebot-policy)
foreach(binary robot odometry fusion reference policy sim teleop launch)
  scenebot_next_domain(domain)
  scenebot_next_domain(unused_env_domain)
  scenebot_next_domain(unused_flag_domain)
  add_test(NAME transport.cli.${binary} COMMAND transport_cli_test --gtest_filter=Binaries/TransportCli.*/${binary})
  set_tests_properties(transport.cli.${binary} PROPERTIES ENVIRONMENT "SCENEBOT_TEST_DOMAIN=${domain}"
                       LABELS "dds;integration" TIMEOUT 180)
endforeach()

# e2e.TeleopEStop.<vendor>[_security]: the deployment loop under scenebot-launch (--domain over the file's
# domain 0), `scenebot teleop` processes on the right and the wrong domain, key to damping on rt/lowcmd.
# RUN_SERIAL: six services fill the two cores (as e2e.DeployLoop). Two domains each (D, and D+1 the wrong one).
add_executable(teleop_estop_test e2e/teleop_estop_test.cpp)
target_link_libraries(teleop_estop_test PRIVATE scenebot::common GTest::gtest_main scenebot_test_support)
target_compile_definitions(teleop_estop_test PRIVATE SCENEBOT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
set_target_properties(teleop_estop_test PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin/tests)
add_dependencies(teleop_estop_test scenebot scenebot-launch scenebot-sim scenebot-robot scenebot-odometry scenebot-fusion
                 scenebot-reference scenebot-policy)
foreach(variant cyclonedds fastdds cyclonedds_security)
  if(variant STREQUAL "fastdds" AND NOT SCENEBOT_WITH_FASTDDS)
    continue()
  endif()
  scenebot_loop_variant(${variant} vendor security)
  scenebot_next_domain(domain)
  scenebot_next_domain(unused_wrong_domain)
  add_test(NAME e2e.TeleopEStop.${variant} COMMAND teleop_estop_test)
  set_tests_properties(e2e.TeleopEStop.${variant} PROPERTIES
    ENVIRONMENT "SCENEBOT_TEST_DOMAIN=${domain};SCENEBOT_TEST_DDS=${vendor};SCENEBOT_TEST_SECURITY=${security}"
    LABELS "e2e;dds" TIMEOUT 300 RUN_SERIAL TRUE)
endforeach()

# --- two hosts for real (issue #24): network namespaces joined by a veth (tests/support/netns.hpp) ----
# e2e.TwoHosts.LaptopAndRobot.<variant>: deploy/launch/robot.yaml (+ scenebot-sim as the firmware) in
# one namespace, deploy/launch/laptop.yaml in the other, as README's "Running on two machines" says.
# e2e.TwoHosts.RemoteWorkers.<vendor>: the learner and two scenebot-workers on three hosts, one cut off.
# e2e.TwoHosts.LinkFaults: loss (nftables), outages (ip link down) on the laptop's link (README "Faults").
# They need root (ip netns); without it they skip. RUN_SERIAL: the services fill the two cores.
add_executable(two_hosts_test e2e/two_hosts_test.cpp)
target_link_libraries(two_hosts_test PRIVATE scenebot::common GTest::gtest_main scenebot_test_support)
target_compile_definitions(two_hosts_test PRIVATE SCENEBOT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
set_target_properties(two_hosts_test PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin/tests)
add_dependencies(two_hosts_test scenebot-launch scenebot-sim scenebot-robot scenebot-odometry
                 scenebot-fusion scenebot-reference scenebot-policy)
foreach(variant cyclonedds fastdds cyclonedds_security)
  if(variant STREQUAL "fastdds" AND NOT SCENEBOT_WITH_FASTDDS)
    continue()
  endif()
  scenebot_loop_variant(${variant} vendor security)
  scenebot_next_domain(domain)
  add_test(NAME e2e.TwoHosts.LaptopAndRobot.${variant} COMMAND two_hosts_test --gtest_filter=TwoHosts.LaptopAndRobotStandTenSeconds)
  set_tests_properties(e2e.TwoHosts.LaptopAndRobot.${variant} PROPERTIES
    ENVIRONMENT "SCENEBOT_TEST_DOMAIN=${domain};SCENEBOT_TEST_DDS=${vendor};SCENEBOT_TEST_SECURITY=${security}"
    LABELS "e2e;dds;root" TIMEOUT 300 RUN_SERIAL TRUE)
endforeach()
# e2e.TwoHosts.DelayedLink: the same stand with rt/scenebot/* 10 ms late each way (SCENEBOT_FAULTS).
scenebot_next_domain(domain)
add_test(NAME e2e.TwoHosts.DelayedLink COMMAND two_hosts_test --gtest_filter=TwoHosts.DelayedLinkKeepsDriving)
set_tests_properties(e2e.TwoHosts.DelayedLink PROPERTIES
  ENVIRONMENT "SCENEBOT_TEST_DOMAIN=${domain};SCENEBOT_TEST_DDS=cyclonedds" LABELS "e2e;dds;root" TIMEOUT 300 RUN_SERIAL TRUE)
# e2e.TwoHosts.LinkFaults: loss (nftables), outages (ip link down) on the laptop's link; README "Faults".
scenebot_next_domain(domain)
add_test(NAME e2e.TwoHosts.LinkFaults COMMAND two_hosts_test --gtest_filter=TwoHosts.LinkFaultsDampOrKeepDriving)
set_tests_properties(e2e.TwoHosts.LinkFaults PROPERTIES
  ENVIRONMENT "SCENEBOT_TEST_DOMAIN=${domain};SCENEBOT_TEST_DDS=cyclonedds" LABELS "e2e;dds;root" TIMEOUT 300 RUN_SERIAL TRUE)
foreach(vendor cyclonedds fastdds)
  if(vendor STREQUAL "fastdds" AND NOT SCENEBOT_WITH_FASTDDS)
    continue()
  endif()
  scenebot_next_domain(domain)
  add_test(NAME e2e.TwoHosts.LowStateRoundTrip.${vendor} COMMAND two_hosts_test --gtest_filter=TwoHosts.LowStateRoundTripAcrossTheLink)
  set_tests_properties(e2e.TwoHosts.LowStateRoundTrip.${vendor} PROPERTIES
    ENVIRONMENT "SCENEBOT_TEST_DOMAIN=${domain};SCENEBOT_TEST_DDS=${vendor}" LABELS "e2e;dds;root" TIMEOUT 120 RUN_SERIAL TRUE)
endforeach()
add_executable(remote_workers_test rl/remote_workers_test.cpp)
target_link_libraries(remote_workers_test PRIVATE scenebot::common GTest::gtest_main scenebot_test_support)
set_target_properties(remote_workers_test PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin/tests)
add_dependencies(remote_workers_test scenebot scenebot-worker)
foreach(vendor cyclonedds fastdds)
  if(vendor STREQUAL "fastdds" AND NOT SCENEBOT_WITH_FASTDDS)
    continue()
  endif()
  scenebot_next_domain(domain)
  add_test(NAME e2e.TwoHosts.RemoteWorkers.${vendor}
           COMMAND remote_workers_test --gtest_filter=TwoHosts.RemoteWorkersTrainAndACutLinkCostsThroughputOnly)
  set_tests_properties(e2e.TwoHosts.RemoteWorkers.${vendor} PROPERTIES
    ENVIRONMENT "SCENEBOT_TEST_DOMAIN=${domain};SCENEBOT_TEST_DDS=${vendor}" LABELS "e2e;dds;root" TIMEOUT 900 RUN_SERIAL TRUE)
endforeach()

# --- fuzz targets (tests/fuzz): without SCENEBOT_FUZZ, each harness replays its corpus under ctest --
add_subdirectory(fuzz)

# --- every unit-test binary but the libtorch ones (scripts/test_sanitizers.sh builds this) ---------
get_property(unit_targets GLOBAL PROPERTY SCENEBOT_UNIT_TARGETS)
add_custom_target(scenebot-unit-tests)
add_dependencies(scenebot-unit-tests ${unit_targets})
add_subdirectory(security)
add_subdirectory(faults)

