# Sources of calib/geometry are added here with target_sources(spancal_calib PRIVATE ...).
# disc_projection.hpp is header-only (templated for Ceres Jets).
target_sources(spancal_calib PRIVATE homography.cpp planar_pose.cpp point_set_alignment.cpp)
