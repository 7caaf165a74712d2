# Method L: one-dimensional target (Liu, Zhang, Wei 2008).
target_sources(spancal_calib PRIVATE bar_target.cpp line_map.cpp essential.cpp line_linear.cpp
                                     line_simulation.cpp line_bundle.cpp line_solver.cpp
                                     line_checks.cpp)
# The bar detector builds on calib/detect's blob detector (until that lands, it is skipped).
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/line_detector.cpp AND EXISTS ${PROJECT_SOURCE_DIR}/calib/detect/blob.hpp)
  target_sources(spancal_calib PRIVATE line_detector.cpp)
endif()
