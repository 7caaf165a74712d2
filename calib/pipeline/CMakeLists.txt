# calib/pipeline: a session detected once, each method's pipeline, the result records.
spancal_calib_floor(pipeline
  SOURCES session_detection.cpp rod_pipeline.cpp line_pipeline.cpp result_records.cpp
  USES core detect geometry io line optim report rod
  LIBS ${OpenCV_LIBS})
