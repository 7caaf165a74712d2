# calib/intrinsics: the separate intrinsics calibration (`spancal intrinsics`).
spancal_calib_floor(intrinsics SOURCES intrinsics_calibration.cpp free_view_poses.cpp USES core geometry optim target
                    LIBS ${OpenCV_LIBS})
