# Detection benchmarks: bench_detect (Google Benchmark: ours vs cv::findCirclesGrid + solvePnP)
# and bench_detect_accuracy (centre-estimator study, a printed table). Both also run the
# detector as it was before issue 23 (baseline/, a frozen copy) for A/B figures in one run.
set(SPANCAL_DETECT_BASELINE
    ${CMAKE_CURRENT_SOURCE_DIR}/baseline/blob_detector.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/baseline/blob_measure.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/baseline/circle_grid_detector.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/baseline/ellipse_fit.cpp)
add_library(spancal_detect_baseline STATIC ${SPANCAL_DETECT_BASELINE})
target_link_libraries(spancal_detect_baseline PUBLIC spancal_calib PRIVATE spancal_warnings)
# The same flags as the product's detection sources (calib/detect/CMakeLists.txt).
set_source_files_properties(
  ${CMAKE_CURRENT_SOURCE_DIR}/baseline/blob_measure.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/baseline/blob_detector.cpp PROPERTIES COMPILE_OPTIONS "-O3")
add_executable(bench_detect_accuracy detect_accuracy.cpp)
target_link_libraries(bench_detect_accuracy PRIVATE spancal_detect_baseline spancal_calib
                                                    spancal_warnings)
add_executable(bench_detect bench_detect.cpp)
target_link_libraries(bench_detect PRIVATE spancal_detect_baseline spancal_calib spancal_warnings
                                           benchmark::benchmark)
