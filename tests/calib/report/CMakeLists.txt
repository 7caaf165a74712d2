# The report test checks the HTML strictly with libxml2 (Debian libxml2-dev, installed by
# tools/bootstrap.sh): required, so that the check can never be skipped silently.
pkg_check_modules(LIBXML2 REQUIRED IMPORTED_TARGET libxml-2.0)
spancal_add_test(test_calib_report SOURCES test_report.cpp test_svg.cpp
                 LIBS spancal_calib PkgConfig::LIBXML2)
