# calib/render: exact anti-aliased rendering of planar scenes (tests, simulation, fake cameras).
target_sources(spancal_calib PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/planar_scene.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/render.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/disc_image.cpp)
