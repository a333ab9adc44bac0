# scenebot-reference: clip streaming at 50 Hz with contact commands (laptop side). It streams
# reference files computed offline (`scenebot reference-file`, `scenebot reconstruct`), so it links
# common alone: no trainer, no MuJoCo (tests/CMakeLists.txt checks the binary).
add_library(scenebot_reference_streamer STATIC src/reference_streamer.cpp)
target_include_directories(scenebot_reference_streamer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(scenebot_reference_streamer PUBLIC scenebot::common)
add_executable(scenebot-reference src/reference_main.cpp)
target_link_libraries(scenebot-reference PRIVATE scenebot_reference_streamer CLI11::CLI11)
