target_sources(spancal_calib PRIVATE svg.cpp report_builder.cpp report_plots.cpp html_report.cpp)
