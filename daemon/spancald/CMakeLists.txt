# spancald: the calibration service. spancald_core holds everything of the service but main(),
# so tests link the same code the service runs; what the CLI shares with it is in daemon/common.
add_library(spancald_core STATIC
  control_server.cpp
  notify.cpp
  placement_guidance.cpp
  real_seams.cpp
  request_schema.cpp
  service.cpp
  service_report.cpp
  session_machine.cpp
  session_recorder.cpp
  worker.cpp)
target_include_directories(spancald_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(spancald_core
  PUBLIC spancal_daemon_common spancal_calib spancal_acquire nlohmann_json::nlohmann_json
         spdlog::spdlog PkgConfig::SYSTEMD
  PRIVATE spancal_version spancal_warnings)

add_executable(spancald main.cpp)
target_link_libraries(spancald PRIVATE spancald_core spancal_version CLI11::CLI11 spancal_warnings)
install(TARGETS spancald DESTINATION ${CMAKE_INSTALL_BINDIR})

# A known rig on in-process fake cameras: end-to-end tests, the latency benchmark, the demo.
add_library(spancald_demo STATIC demo_rig.cpp)
target_link_libraries(spancald_demo PUBLIC spancald_core PRIVATE spancal_warnings)

# tools/demo.sh: the service on fake cameras through a scripted session (docs/daemon.md).
add_executable(spancald-demo demo_main.cpp)
target_link_libraries(spancald-demo PRIVATE spancald_demo CLI11::CLI11 spancal_warnings)

# tools/try-live.sh: a rendered rig on GigE Vision fakes for the real spancald (not installed).
add_executable(spancal-fake-rig fake_rig_main.cpp)
target_link_libraries(spancal-fake-rig PRIVATE spancald_demo CLI11::CLI11 spancal_warnings)
