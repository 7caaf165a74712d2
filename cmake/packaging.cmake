# The Debian package (tools/package.sh): CPack's DEB generator over the install rules above.
# Why CPack and not debhelper: the install rules are the one description of what goes where;
# CPack packs exactly them, dpkg-shlibdeps gives the library dependencies, and it needs no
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
# Depends: the binaries' shared libraries as dpkg-shlibdeps names them (tools/package.sh runs
# it and passes SPANCAL_DEB_SHLIBS), and systemd, which runs the service and whose sysusers /
# tmpfiles the postinst applies.
set(SPANCAL_DEB_SHLIBS "" CACHE STRING "shlibs:Depends of the binaries (from dpkg-shlibdeps)")
set(CPACK_DEBIAN_PACKAGE_DEPENDS "systemd")
if(SPANCAL_DEB_SHLIBS)
  string(APPEND CPACK_DEBIAN_PACKAGE_DEPENDS ", ${SPANCAL_DEB_SHLIBS}")
endif()
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "aravis-tools-cli, gpiod")
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
    ${PROJECT_SOURCE_DIR}/cmake/debian/postinst ${PROJECT_SOURCE_DIR}/cmake/debian/prerm
    ${PROJECT_SOURCE_DIR}/cmake/debian/postrm)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)
include(CPack)
