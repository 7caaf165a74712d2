# spancal_calib: the calibration library. Pure computation plus file I/O; it knows nothing of
# cameras (Aravis), GPIO or the daemon. Each sub-folder adds its sources with target_sources().
add_library(spancal_calib STATIC)
target_include_directories(spancal_calib PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(spancal_calib
  PUBLIC spancal_version Eigen3::Eigen ${OpenCV_LIBS} Ceres::ceres nlohmann_json::nlohmann_json
         Threads::Threads
  PRIVATE spancal_warnings)

foreach(part core target render detect geometry optim rod io intrinsics line sim pipeline guidance report check
             controller)
  add_subdirectory(${part})
endforeach()
