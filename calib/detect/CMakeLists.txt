# calib/detect: blobs with sub-pixel centres, and method R's circle-grid detector.
target_sources(spancal_calib PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/ellipse_fit.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/blob_measure.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/blob_detector.cpp)
target_sources(spancal_calib PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/circle_grid_detector.cpp)
