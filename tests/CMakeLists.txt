# tests/ mirrors the component folders. spancal_add_test(NAME SOURCES ... LIBS ... [SERIAL ...])
# builds one GoogleTest executable and registers its tests with CTest. SERIAL names (gtest
# patterns, Suite.Test) the tests that time themselves (CPU seconds, latencies): they are
# RUN_SERIAL, so that `ctest -j` never runs them beside other tests on a loaded machine.
# EXCLUDE: tests of the executable that CTest does not run — only a test that fails on a real,
# documented finding not fixed yet (the reason stands beside each use); run it by hand with
# --gtest_filter to reproduce the finding.
# The sanitizer build runs several times slower (a Monte Carlo coverage test passed CTest's
# 600 s there: docs/reliability.md "Sanitizers"), so its limit is an hour.
if(SPANCAL_SANITIZE)
  set(spancal_test_timeout_s 3600)
else()
  set(spancal_test_timeout_s 600)
endif()
function(spancal_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;SERIAL;EXCLUDE" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main spancal_warnings)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  set(excluded "")
  if(ARG_EXCLUDE)
    list(JOIN ARG_EXCLUDE ":" excluded)
  endif()
  if(ARG_SERIAL)
    list(JOIN ARG_SERIAL ":" serial)
    set(parallel "-${serial}")
    if(excluded)
      string(APPEND parallel ":${excluded}")
    endif()
    gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST TEST_FILTER "${parallel}"
                         PROPERTIES TIMEOUT ${spancal_test_timeout_s})
    gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST TEST_FILTER "${serial}"
                         PROPERTIES TIMEOUT ${spancal_test_timeout_s} RUN_SERIAL TRUE)
  elseif(excluded)
    gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST TEST_FILTER "-${excluded}"
                         PROPERTIES TIMEOUT ${spancal_test_timeout_s})
  else()
    gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST PROPERTIES TIMEOUT ${spancal_test_timeout_s})
  endif()
endfunction()

# A network-namespace test run where none can be made (tests/acquire/no_namespaces): under
# CI=true it must fail naming what is missing, elsewhere be skipped saying so (the output is
# checked: a bare WILL_FAIL would pass on any failure).
function(spancal_add_cannot_run_test program test)
  add_test(NAME ${program}_without_namespaces_cannot_pass
           COMMAND sh ${PROJECT_SOURCE_DIR}/tests/support/expect_cannot_run.sh
                   $<TARGET_FILE:no_namespaces> $<TARGET_FILE:${program}> ${test})
  set_tests_properties(${program}_without_namespaces_cannot_pass PROPERTIES TIMEOUT 60)
endfunction()

add_subdirectory(calib)
foreach(part acquire daemon systemd cli process tools)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()
