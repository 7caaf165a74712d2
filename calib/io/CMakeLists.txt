# calib/io: the files calib/ reads and writes (sessions, intrinsics, extrinsics, camera models,
# result records), atomically.
spancal_calib_floor(io
  SOURCES atomic_file.cpp input_file.cpp intrinsics_file.cpp json_file.cpp method_parts.cpp
          session.cpp result_record.cpp extrinsics_file.cpp camera_model_file.cpp
  USES core line optim target
  LIBS nlohmann_json::nlohmann_json ${OpenCV_LIBS} spancal_version)
