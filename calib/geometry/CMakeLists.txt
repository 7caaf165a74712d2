# calib/geometry: homographies, planar poses, point-set alignment. disc_projection.hpp is
# header-only (templated for Ceres Jets).
spancal_calib_floor(geometry SOURCES homography.cpp planar_pose.cpp point_set_alignment.cpp USES core)
