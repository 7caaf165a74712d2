# systemd/: the unit, sysusers.d, tmpfiles.d, udev rule and sysctl.d file (docs/install.md).
set(SPANCAL_SYSTEMD_UNITDIR "lib/systemd/system" CACHE STRING "where the unit is installed")
install(FILES spancald.service DESTINATION ${SPANCAL_SYSTEMD_UNITDIR})
install(FILES spancal.sysusers.conf DESTINATION lib/sysusers.d RENAME spancal.conf)
install(FILES spancal.tmpfiles.conf DESTINATION lib/tmpfiles.d RENAME spancal.conf)
install(FILES 60-spancal-gpio.rules DESTINATION lib/udev/rules.d)
install(FILES spancal.sysctl.conf DESTINATION lib/sysctl.d RENAME 60-spancal.conf)
# Examples a site copies and fills in (docs/output-format.md, "Learning of a commit").
install(FILES spancal-commit-hook.path spancal-commit-hook.service
        DESTINATION ${CMAKE_INSTALL_DOCDIR}/examples/systemd)
