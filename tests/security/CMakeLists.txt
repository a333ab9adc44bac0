# DDS-Security (docs/SECURITY.md): scripts/security/make_ca.sh's files on both vendors over loopback DDS.
# Every participant is a scenebot-security-probe process (as the services are: Cyclone keeps one
# security context per domain and process). Each ctest runs in its own domain; the test makes a CA for
# it in a temporary folder.
add_executable(scenebot-security-probe security_probe.cpp)
target_link_libraries(scenebot-security-probe PRIVATE scenebot::common CLI11::CLI11)
set_target_properties(scenebot-security-probe PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin/tests)

add_executable(security_test security_test.cpp)
target_link_libraries(security_test PRIVATE scenebot::common GTest::gtest_main scenebot_test_support)
target_compile_definitions(security_test PRIVATE SCENEBOT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
set_target_properties(security_test PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin/tests)
# The services: SecuredServicesRunTheSimulatorLoop runs them all, AServiceWithAMissingFile... the fusion.
add_dependencies(security_test scenebot-security-probe scenebot-launch scenebot-sim scenebot-robot scenebot-odometry
                 scenebot-fusion scenebot-reference scenebot-policy)

# security_test(<gtest name> <ctest name>)
function(security_test filter name)
  scenebot_next_domain(domain)
  add_test(NAME ${name} COMMAND security_test --gtest_filter=${filter})
  set_tests_properties(${name} PROPERTIES ENVIRONMENT "SCENEBOT_TEST_DOMAIN=${domain}"
                       LABELS "dds;integration;security" TIMEOUT 180)
endfunction()

if(SCENEBOT_WITH_FASTDDS AND SCENEBOT_WITH_CYCLONEDDS)
  # security.<case>.<writer>_to_<reader>. Each vendor securing itself: every case.
  set(cases AuthenticatedPolicyTargetsReachTheRobot UnauthenticatedJointTargetsAreIgnored
            UnauthenticatedReaderGetsNoRootState PermissionsRefuseTopicsTheIdentityDoesNotList
            ClosedDomainEncryptsWholeMessagesAndAdmitsNoOne)
  foreach(case ${cases})
    foreach(pair fastdds_to_fastdds cyclonedds_to_cyclonedds)
      security_test(Vendors/Secured.${case}/${pair} security.${case}.${pair})
    endforeach()
  endforeach()
  # Fast <-> Cyclone authenticate only where the Cyclone participant's GUID prefix is the smaller
  # (security.MixedVendorRoleOrder; guid_prefixes.txt: reference > policy > robot > fusion), so a
  # mixed pair runs a case only in the direction where that holds for its two identities.
  foreach(case AuthenticatedPolicyTargetsReachTheRobot UnauthenticatedJointTargetsAreIgnored   # policy > robot
               PermissionsRefuseTopicsTheIdentityDoesNotList)                                 # reference > policy
    security_test(Vendors/Secured.${case}/fastdds_to_cyclonedds security.${case}.fastdds_to_cyclonedds)
  endforeach()
  security_test(Vendors/Secured.UnauthenticatedReaderGetsNoRootState/cyclonedds_to_fastdds  # policy > fusion
                security.UnauthenticatedReaderGetsNoRootState.cyclonedds_to_fastdds)
  security_test(Probes.MixedVendorsAuthenticateOnlyWhenCycloneBeginsTheHandshake security.MixedVendorRoleOrder)
  # Six services and the launcher on a 2-core machine: alone, as e2e.DeployLoop.
  security_test(Probes.SecuredServicesRunTheSimulatorLoop security.SecuredServicesRunTheSimulatorLoop)
  set_tests_properties(security.SecuredServicesRunTheSimulatorLoop PROPERTIES RUN_SERIAL TRUE LABELS "e2e;dds;security")
  # Unitree's open topics reach a secured reader only on Cyclone <-> Cyclone (Fast DDS 2.9 does not
  # honour allow_unauthenticated_participants; an unsecured Fast writer does not match a secured
  # Cyclone reader either): docs/SECURITY.md.
  security_test(Vendors/Secured.UnitreeLowStateFromAnUnauthenticatedRobotStillArrives/cyclonedds_to_cyclonedds
                security.UnitreeLowStateFromAnUnauthenticatedRobotStillArrives.cyclonedds_to_cyclonedds)

  # security.settings.*: bad settings are errors naming the file; never a participant without security.
  foreach(test Vendors/SecuritySettings.MissingOrUnreadableFilesAreErrorsNamingThem/fastdds
               Vendors/SecuritySettings.MissingOrUnreadableFilesAreErrorsNamingThem/cyclonedds
               Vendors/SecuritySettings.FilesThatDoNotVerifyAreRefusedByTheVendor/fastdds
               Vendors/SecuritySettings.FilesThatDoNotVerifyAreRefusedByTheVendor/cyclonedds
               SecurityConfig.EnvironmentAndYamlSelectTheFiles
               SecurityConfig.AServiceWithAMissingFileExitsNamingIt)
    string(REGEX REPLACE "^Vendors/" "" name "${test}")
    string(REPLACE "/" "." name "${name}")
    security_test(${test} security.settings.${name})
  endforeach()
endif()
