# common/: the typed DDS transport with its two backends, robot wire helpers (Unitree CRC), the G1
# joint table and model asset, YAML config. Lean on purpose (DDS, Eigen, yaml-cpp, spdlog): the
# robot-side binary links it, and no MuJoCo, PCL or libtorch may come with it.
set(sources
  src/transport/participant.cpp
  src/transport/heartbeat.cpp
  src/transport/service.cpp
  src/transport/security.cpp
  src/transport/faults.cpp
  src/robot/crc.cpp
  src/robot/g1_model.cpp
  src/core/config.cpp
  src/core/data.cpp
  src/core/progress.cpp
  src/core/thread_pool.cpp
  src/core/child_process.cpp
  src/core/image.cpp
  src/control/observation.cpp
  src/control/policy.cpp
  src/motion/motion.cpp
  src/motion/bvh.cpp
  src/motion/g1_csv.cpp
  src/motion/npy.cpp
  src/motion/npz.cpp
  src/motion/motion_npz.cpp
  src/motion/holosoma.cpp
  src/motion/omomo.cpp
  src/motion/resample.cpp
  src/motion/label_track.cpp
  src/motion/reference_file.cpp)
if(SCENEBOT_WITH_FASTDDS)
  list(APPEND sources src/transport/fastdds_backend.cpp)
endif()
if(SCENEBOT_WITH_CYCLONEDDS)
  list(APPEND sources src/transport/cyclonedds_backend.cpp)
endif()
add_library(scenebot_common STATIC ${sources})
add_library(scenebot::common ALIAS scenebot_common)
target_include_directories(scenebot_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# libzip via pkg-config: Debian's libzip CMake config demands the zipcmp/zipmerge/ziptool binaries.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET libzip)
target_link_libraries(scenebot_common PUBLIC scenebot::msgs Eigen3::Eigen yaml-cpp spdlog::spdlog Threads::Threads
                      PRIVATE PkgConfig::LIBZIP)
# PNG files for pictures (src/core/image.cpp)
# safetensors headers (src/control/policy.cpp)
find_package(nlohmann_json 3 REQUIRED)
target_link_libraries(scenebot_common PRIVATE nlohmann_json::nlohmann_json)
find_package(PNG REQUIRED)
target_link_libraries(scenebot_common PRIVATE PNG::PNG)
if(SCENEBOT_WITH_FASTDDS)
  target_link_libraries(scenebot_common PRIVATE fastrtps fastcdr)
endif()
if(SCENEBOT_WITH_CYCLONEDDS)
  target_link_libraries(scenebot_common PRIVATE CycloneDDS::ddsc)
endif()
target_compile_definitions(scenebot_common PRIVATE SCENEBOT_ASSET_DIR="${CMAKE_CURRENT_SOURCE_DIR}/assets"
                                                   SCENEBOT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
