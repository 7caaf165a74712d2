# The floors of calib/, lowest first (docs/design.md "The layers of calib/"). A floor may use the
# floors before it, never one after it: calib/CMakeLists.txt refuses a floor whose USES names a
# higher one, and cmake/check_layers.cmake refuses an include of a floor the including floor
# does not list in its USES. A new folder of calib/ takes its place here.
set(SPANCAL_CALIB_LAYERS core target geometry render detect optim intrinsics rod line io sim guidance
                         report pipeline check controller)
