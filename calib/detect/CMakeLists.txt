# calib/detect: blobs with sub-pixel centres, and method R's circle-grid detector.
spancal_calib_floor(detect
  SOURCES ellipse_fit.cpp band_classify.cpp blob_measure.cpp blob_detector.cpp circle_grid_detector.cpp
  USES core geometry target
  LIBS ${OpenCV_LIBS})
# The per-pixel loops of segmentation and measurement are written element-wise so that they
# vectorise; GCC 12 does so at -O3 (its -O2 cost model rarely does). See docs/performance.md.
set_source_files_properties(band_classify.cpp blob_detector.cpp PROPERTIES COMPILE_OPTIONS "-O3")
# Floating-point sums that may be reassociated say so with `#pragma omp simd reduction`
# (OpenMP's SIMD directives only: no threads, no runtime).
set_source_files_properties(blob_measure.cpp PROPERTIES COMPILE_OPTIONS "-O3;-fopenmp-simd")
