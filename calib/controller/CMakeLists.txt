# calib/controller: the method registry and the controller over the methods' pipelines and
# checks: the top floor of calib/ (docs/design.md "The layers").
spancal_calib_floor(controller SOURCES calibration_method.cpp USES check core io optim pipeline sim LIBS ${OpenCV_LIBS})
