# spancal_acquire: cameras (Aravis), triggering and GPIO. Never includes calib/ or daemon/.
add_library(spancal_acquire STATIC
  action_command.cpp
  camera.cpp
  discovery.cpp
  frame.cpp
  frame_set.cpp
  gpio_controller.cpp
  gpio_libgpiod.cpp
  gpio_pipe_backend.cpp
  known_cameras.cpp
  rig.cpp)
target_include_directories(spancal_acquire PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(spancal_acquire
  PUBLIC spdlog::spdlog PkgConfig::ARAVIS
  PRIVATE PkgConfig::GPIODCXX spancal_warnings)
