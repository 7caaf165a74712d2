# The Debian package (tools/package.sh): CPack's DEB generator over the install rules above.
# Why CPack and not debhelper: the install rules are the one description of what goes where;
# CPack packs exactly them, with dpkg-shlibdeps for the library dependencies, and needs no
# second build description (debian/rules re-running CMake) to keep in step. What debhelper
# would add (dh_installsystemd, dh_installsysusers snippets) is the short maintainer scripts in
# cmake/debian/, written out.
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME spancal)
set(CPACK_PACKAGE_VENDOR spancal)
set(CPACK_PACKAGE_CONTACT "spancal maintainers <spancal@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "calibration appliance for multi-camera measurement rigs without a common field of view")
set(CPACK_DEBIAN_PACKAGE_DESCRIPTION
    "spancald finds the extrinsics (T_base_cam) of GigE Vision cameras metres apart\n\
by a planar circle target moved along a rod (method R) or a 1-D bar (method L), driven by a\n\
foot switch and lamps on GPIO, and commits them atomically for the measurement software.\n\
spancal is its client and the offline tool (simulate, solve, report, compare, cameras, gpio).")
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)  # spancal_<version>_<arch>.deb
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)   # Depends: from the binaries' shared libraries
# systemd runs the service and its postinst applies sysusers/tmpfiles/sysctl/udev.
set(CPACK_DEBIAN_PACKAGE_DEPENDS "systemd")
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "aravis-tools-cli, gpiod")
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
    ${PROJECT_SOURCE_DIR}/cmake/debian/postinst ${PROJECT_SOURCE_DIR}/cmake/debian/prerm
    ${PROJECT_SOURCE_DIR}/cmake/debian/postrm)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)
include(CPack)
