# spancal_calib: the calibration library. Pure computation plus file I/O; it knows nothing of
# cameras (Aravis), GPIO or the daemon. One static library per folder (a floor), each stating the
# floors it uses, so that a call into a floor that is not below fails to link; spancal_calib is
# all of them, for the programs and tests.
include(${PROJECT_SOURCE_DIR}/cmake/calib_layers.cmake)

# spancal_calib_floor(<floor> SOURCES <.cpp ...> [USES <floors below ...>] [LIBS <libraries ...>])
function(spancal_calib_floor floor)
  cmake_parse_arguments(F "" "" "SOURCES;USES;LIBS" ${ARGN})
  list(FIND SPANCAL_CALIB_LAYERS ${floor} own)
  if(own LESS 0)
    message(FATAL_ERROR "calib/${floor}: not a floor of cmake/calib_layers.cmake")
  endif()
  set(uses)
  foreach(used IN LISTS F_USES)
    list(FIND SPANCAL_CALIB_LAYERS ${used} theirs)
    if(theirs LESS 0 OR NOT theirs LESS own)
      message(FATAL_ERROR "calib/${floor} uses calib/${used}, which is not a floor below it "
                          "(cmake/calib_layers.cmake)")
    endif()
    list(APPEND uses spancal_calib_${used})
  endforeach()
  add_library(spancal_calib_${floor} STATIC ${F_SOURCES})
  target_include_directories(spancal_calib_${floor} PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(spancal_calib_${floor} PUBLIC ${uses} ${F_LIBS} PRIVATE spancal_warnings)
endfunction()

add_library(spancal_calib INTERFACE)
foreach(floor IN LISTS SPANCAL_CALIB_LAYERS)
  add_subdirectory(${floor})
  target_link_libraries(spancal_calib INTERFACE spancal_calib_${floor})
endforeach()
