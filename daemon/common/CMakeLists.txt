# spancal_daemon_common: what the service and the command-line tool share — the service's
# configuration (parsed and checked), the committed revision's files and store, the session
# report, the start probe and the instance lock. It holds no service state: the CLI links it
# without the service (spancald_core), so an offline command cannot reach into the service.
add_library(spancal_daemon_common STATIC
  check_run.cpp
  commit_store.cpp
  config.cpp
  config_checks.cpp
  input_role.cpp
  instance_lock.cpp
  quality_gates.cpp
  revision_files.cpp
  session_report.cpp
  socket_path.cpp
  start_probe.cpp
  toml_node.cpp)
target_include_directories(spancal_daemon_common PUBLIC ${PROJECT_SOURCE_DIR})
# SHA-256 of the committed files (revision_files.cpp: SHA256SUMS).
find_package(OpenSSL 3 REQUIRED COMPONENTS Crypto)
target_link_libraries(spancal_daemon_common
  PUBLIC spancal_calib spancal_acquire PkgConfig::TOMLPP nlohmann_json::nlohmann_json
         spdlog::spdlog
  PRIVATE OpenSSL::Crypto spancal_version spancal_warnings)
