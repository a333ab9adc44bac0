# common/: transport, robot wire helpers (CRC), the G1 model asset, config and logging.
# Two libraries: scenebot_transport (DDS + CRC, all the robot needs) and scenebot_common (the rest).
set(transport_sources src/transport/participant.cpp src/robot/crc.cpp)
if(SCENEBOT_WITH_FASTDDS)
  list(APPEND transport_sources src/transport/fastdds_backend.cpp)
endif()
if(SCENEBOT_WITH_CYCLONEDDS)
  list(APPEND transport_sources src/transport/cyclonedds_backend.cpp)
endif()
add_library(scenebot_transport STATIC ${transport_sources})
add_library(scenebot::transport ALIAS scenebot_transport)
target_include_directories(scenebot_transport PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(scenebot_transport PUBLIC scenebot::msgs Threads::Threads)
if(SCENEBOT_WITH_FASTDDS)
  target_link_libraries(scenebot_transport PRIVATE fastrtps fastcdr)
endif()
if(SCENEBOT_WITH_CYCLONEDDS)
  target_link_libraries(scenebot_transport PRIVATE CycloneDDS::ddsc)
endif()

add_library(scenebot_common STATIC src/core/config.cpp src/robot/g1_model.cpp)
add_library(scenebot::common ALIAS scenebot_common)
target_include_directories(scenebot_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(scenebot_common PUBLIC scenebot::transport Eigen3::Eigen yaml-cpp spdlog::spdlog
                      PRIVATE mujoco::mujoco)
target_compile_definitions(scenebot_common PRIVATE
  SCENEBOT_ASSET_DIR="${CMAKE_CURRENT_SOURCE_DIR}/assets")
