# The method registry and the controller over the methods' pipelines and checks: the top floor
# of calib/ (docs/design.md "The layers").
target_sources(spancal_calib PRIVATE calibration_method.cpp)
