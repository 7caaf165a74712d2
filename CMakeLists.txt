cmake_minimum_required(VERSION 3.25)
project(spancal VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

# Warnings as errors are for the developers' and CI's builds (tools/bootstrap.sh turns it on):
# a packager's or user's plain `cmake` with another compiler or build type must still build.
option(SPANCAL_WERROR "Treat warnings as errors (developers, CI)" OFF)
option(SPANCAL_BUILD_TESTS "Build the test suite" ON)
option(SPANCAL_BUILD_BENCH "Build the benchmarks" ON)
# Debug information compressed (zlib) in objects and programs: uncompressed, a RelWithDebInfo
# tree with its ~35 test and bench programs took 7.1 GB (each links Eigen/Ceres-heavy calib/ at
# ~250 MB) and a CI machine whose shared disk was nearly full failed at `ar` with ENOSPC. gdb,
# addr2line and the sanitizers read compressed sections.
option(SPANCAL_COMPRESS_DEBUG "Compress debug sections (-gz) in Debug and RelWithDebInfo" ON)
if(SPANCAL_COMPRESS_DEBUG)
  add_compile_options($<$<CONFIG:Debug,RelWithDebInfo>:-gz>)
  add_link_options($<$<CONFIG:Debug,RelWithDebInfo>:-gz>)
endif()

# AddressSanitizer + UndefinedBehaviorSanitizer on every target, for `tools/test.sh --sanitize`
# (its own tree, build-sanitize/; docs/reliability.md): memory errors that do not crash and
# undefined behaviour become test failures. -fno-sanitize-recover: undefined behaviour stops
# the program like an ASan error instead of printing a line a passing test would hide.
option(SPANCAL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
if(SPANCAL_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# Warnings apply to our targets only (not to third-party headers, which are SYSTEM).
add_library(spancal_warnings INTERFACE)
target_compile_options(spancal_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                                                  -Wnon-virtual-dtor -Wold-style-cast)
if(SPANCAL_WERROR)
  target_compile_options(spancal_warnings INTERFACE -Werror)
endif()
# GCC 12 with -fsanitize=address warns "may be used uninitialized" inside libstdc++'s <regex>
# (std::function in _NFA's states, tests/daemon/test_config.cpp): a false positive of the
# instrumented code that stopped the sanitizer build under -Werror. The normal builds keep it.
if(SPANCAL_SANITIZE)
  target_compile_options(spancal_warnings INTERFACE -Wno-maybe-uninitialized)
endif()

find_package(PkgConfig REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs calib3d features2d)
find_package(Ceres 2.1 REQUIRED)
find_package(spdlog REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
pkg_check_modules(ARAVIS REQUIRED IMPORTED_TARGET aravis-0.8)
pkg_check_modules(GPIODCXX REQUIRED IMPORTED_TARGET libgpiodcxx)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)

include(GNUInstallDirs)
# The version every program prints (--version) and every result file and report carries.
configure_file(cmake/version.hpp.in ${PROJECT_BINARY_DIR}/generated/spancal_version.hpp @ONLY)
add_library(spancal_version INTERFACE)
target_include_directories(spancal_version INTERFACE ${PROJECT_BINARY_DIR}/generated)

add_subdirectory(calib)
add_subdirectory(acquire)
add_subdirectory(daemon)
add_subdirectory(systemd)
add_subdirectory(docs)
include(cmake/packaging.cmake)

if(SPANCAL_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  include(GoogleTest)
  add_subdirectory(tests)
endif()

if(SPANCAL_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
