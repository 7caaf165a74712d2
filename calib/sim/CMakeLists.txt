# calib/sim: rendered sessions of both methods (studies, tests, the fake cameras).
spancal_calib_floor(sim SOURCES rod_session.cpp line_session.cpp rig_simulation.cpp
                    USES core io line render rod LIBS ${OpenCV_LIBS})
