# What the accuracy studies share (command line, drawn inputs and their tables, the rig-check
# studies' movement grid, rendered views of both methods and their truth, the mistakes studies'
# rows): one copy, linked by each study.
add_library(spancal_bench_support STATIC command_line.cpp drawn_inputs.cpp rig_check_study.cpp
                                         rod_views.cpp line_sessions.cpp disc_truth.cpp
                                         gate_rows.cpp)
target_link_libraries(spancal_bench_support PUBLIC spancal_calib PRIVATE spancal_warnings)
