# calib/render: exact anti-aliased rendering of planar scenes (tests, simulation, fake cameras).
spancal_calib_floor(render
  SOURCES planar_scene.cpp render.cpp disc_image.cpp
  USES core target
  LIBS Ceres::ceres ${OpenCV_LIBS})
