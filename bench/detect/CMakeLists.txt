# Detection benchmarks: bench_detect (Google Benchmark: ours vs cv::findCirclesGrid + solvePnP)
# and bench_detect_accuracy (centre-estimator study, a printed table). Both also run the
# detector as it was before issue 23 for A/B figures in one run. That baseline is not a copy kept
# in the tree: it is taken from git history (SPANCAL_DETECT_BASELINE_REV) at configure time into
# the build tree, moved to namespace spancal::baseline (declared in baseline/baseline.hpp).
set(SPANCAL_DETECT_BASELINE_REV "64ced65"
    CACHE STRING "Commit whose calib/detect/ the detection benchmarks compare against")
set(baseline_dir ${CMAKE_CURRENT_BINARY_DIR}/baseline_src)
set(baseline_files blob_detector.cpp blob_measure.cpp blob_measure.hpp circle_grid_detector.cpp
                   ellipse_fit.cpp segmentation.hpp)
find_package(Git QUIET)
set(baseline_ok TRUE)
foreach(f IN LISTS baseline_files)
  if(NOT GIT_FOUND)
    set(baseline_ok FALSE)
    break()
  endif()
  execute_process(
    COMMAND ${GIT_EXECUTABLE} -C ${CMAKE_SOURCE_DIR} show
            ${SPANCAL_DETECT_BASELINE_REV}:calib/detect/${f}
    OUTPUT_VARIABLE text RESULT_VARIABLE rc ERROR_QUIET)
  if(NOT rc EQUAL 0)
    set(baseline_ok FALSE)
    break()
  endif()
  # The same code in its own namespace, including its own headers and the baseline's API.
  string(REPLACE "namespace spancal::detail" "namespace spancal::baseline::detail" text "${text}")
  string(REPLACE "namespace spancal {" "namespace spancal::baseline {" text "${text}")
  string(REPLACE "}  // namespace spancal\n" "}  // namespace spancal::baseline\n" text "${text}")
  string(REPLACE "\"calib/detect/blob_measure.hpp\"" "\"baseline_src/blob_measure.hpp\"" text
                 "${text}")
  string(REPLACE "\"calib/detect/segmentation.hpp\"" "\"baseline_src/segmentation.hpp\"" text
                 "${text}")
  string(REPLACE "\"calib/detect/ellipse_fit.hpp\"" "\"bench/detect/baseline/baseline.hpp\"" text
                 "${text}")
  # Rewritten only when it changes, so a re-configure does not rebuild it.
  file(WRITE ${baseline_dir}/${f}.new "${text}")
  configure_file(${baseline_dir}/${f}.new ${baseline_dir}/${f} COPYONLY)
endforeach()
if(NOT baseline_ok)
  message(WARNING "bench/detect: commit ${SPANCAL_DETECT_BASELINE_REV} is not in this checkout's "
                  "git history (a shallow clone or a source tarball): bench_detect and "
                  "bench_detect_accuracy are not built. Set SPANCAL_DETECT_BASELINE_REV to a "
                  "commit that is, or fetch the history.")
  return()
endif()
set(baseline_sources ${baseline_dir}/blob_detector.cpp ${baseline_dir}/blob_measure.cpp
                     ${baseline_dir}/circle_grid_detector.cpp ${baseline_dir}/ellipse_fit.cpp)
add_library(spancal_detect_baseline STATIC ${baseline_sources})
target_include_directories(spancal_detect_baseline PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(spancal_detect_baseline PUBLIC spancal_calib PRIVATE spancal_warnings)
# The same flags as the product's detection sources (calib/detect/CMakeLists.txt).
set_source_files_properties(${baseline_dir}/blob_measure.cpp ${baseline_dir}/blob_detector.cpp
                            PROPERTIES COMPILE_OPTIONS "-O3")
add_executable(bench_detect_accuracy detect_accuracy.cpp)
target_link_libraries(bench_detect_accuracy PRIVATE spancal_detect_baseline spancal_calib
                                                    spancal_warnings)
add_executable(bench_detect bench_detect.cpp)
target_link_libraries(bench_detect PRIVATE spancal_detect_baseline spancal_calib spancal_warnings
                                           benchmark::benchmark)
