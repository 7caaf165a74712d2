# systemd/: the unit, sysusers.d, tmpfiles.d, udev rule and sysctl.d file (docs/install.md).
set(SPANCAL_SYSTEMD_UNITDIR "lib/systemd/system" CACHE STRING "where the unit is installed")
install(FILES spancald.service DESTINATION ${SPANCAL_SYSTEMD_UNITDIR})
install(FILES spancal.sysusers.conf DESTINATION lib/sysusers.d RENAME spancal.conf)
install(FILES spancal.tmpfiles.conf DESTINATION lib/tmpfiles.d RENAME spancal.conf)
install(FILES 60-spancal-gpio.rules DESTINATION lib/udev/rules.d)
install(FILES spancal.sysctl.conf DESTINATION lib/sysctl.d RENAME 60-spancal.conf)
