# Benchmarks (Google Benchmark or benchmark programs). Not run by the test suite.
foreach(part support detect rod line pipeline check acquire daemon)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()
