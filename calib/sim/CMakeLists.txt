# calib/sim: rendered sessions of both methods (studies, tests, the fake cameras), and input
# mistakes made on them (rod_mistakes, line_mistakes: the model-fit gates' tests and studies).
spancal_calib_floor(sim SOURCES rod_session.cpp line_session.cpp rig_simulation.cpp rod_mistakes.cpp
                    line_mistakes.cpp session_mistakes.cpp
                    USES core io line optim render rod LIBS ${OpenCV_LIBS})
