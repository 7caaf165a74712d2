# calib/report: the HTML report and its plots.
spancal_calib_floor(report SOURCES svg.cpp report_builder.cpp report_plots.cpp html_report.cpp
                    USES core guidance io LIBS ${OpenCV_LIBS})
