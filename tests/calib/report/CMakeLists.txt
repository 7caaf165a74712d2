# The report test checks the HTML strictly with libxml2 (Debian libxml2-dev, in the base image).
pkg_check_modules(LIBXML2 IMPORTED_TARGET libxml-2.0)
if(LIBXML2_FOUND)
  spancal_add_test(test_calib_report SOURCES test_report.cpp test_svg.cpp
                   LIBS spancal_calib PkgConfig::LIBXML2)
else()
  message(WARNING "libxml2 (libxml2-dev) not found: test_calib_report is not built")
endif()
