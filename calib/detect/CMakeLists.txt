# calib/detect: blobs with sub-pixel centres, and method R's circle-grid detector.
target_sources(spancal_calib PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/ellipse_fit.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/band_classify.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/blob_measure.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/blob_detector.cpp)
target_sources(spancal_calib PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/circle_grid_detector.cpp)
# The per-pixel loops of segmentation and measurement are written element-wise so that they
# vectorise; GCC 12 does so at -O3 (its -O2 cost model rarely does). See docs/performance.md.
set_source_files_properties(
  ${CMAKE_CURRENT_SOURCE_DIR}/band_classify.cpp ${CMAKE_CURRENT_SOURCE_DIR}/blob_measure.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/blob_detector.cpp TARGET_DIRECTORY spancal_calib PROPERTIES COMPILE_OPTIONS "-O3")
# Floating-point sums that may be reassociated say so with `#pragma omp simd reduction`
# (OpenMP's SIMD directives only: no threads, no runtime).
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/blob_measure.cpp TARGET_DIRECTORY
                            spancal_calib PROPERTIES COMPILE_OPTIONS "-O3;-fopenmp-simd")
