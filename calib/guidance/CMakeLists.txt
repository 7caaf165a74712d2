# calib/guidance: what the operator is told about a shot and the next placement.
spancal_calib_floor(guidance SOURCES guidance.cpp image_figures.cpp USES core LIBS ${OpenCV_LIBS})
