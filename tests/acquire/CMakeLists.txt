spancal_add_test(test_acquire_fake SOURCES test_fake_rig.cpp LIBS spancal_acquire)
spancal_add_test(test_acquire_pure SOURCES test_action_command.cpp test_frame_set.cpp test_config_parse.cpp LIBS spancal_acquire)
spancal_add_test(test_acquire_gpio SOURCES test_gpio.cpp LIBS spancal_acquire
                 SERIAL GpioController.TriggerPulseHasConfiguredWidth)  # < 50 ms
spancal_add_test(test_acquire_gv SOURCES test_gv_loopback.cpp LIBS spancal_acquire)
# Runs a command where no namespace can be made (a seccomp filter refuses unshare and setns).
add_executable(no_namespaces no_namespaces.cpp)
target_link_libraries(no_namespaces PRIVATE spancal_warnings)
spancal_add_cannot_run_test(test_acquire_gv GvLoopback.ThreeCamerasOnOwnAddressesGiveCompleteMatchedSets)
spancal_add_test(test_acquire_rendered SOURCES test_rendered_views.cpp LIBS spancal_acquire spancal_calib)
spancal_add_test(test_acquire_action SOURCES test_action_rig.cpp LIBS spancal_acquire)
