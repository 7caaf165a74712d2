# calib/target: the targets: the circle grid (method R) and the bar of discs (method L).
spancal_calib_floor(target SOURCES circle_grid_target.cpp bar_target.cpp USES core)
