foreach(part core target render detect geometry optim rod io intrinsics line sim pipeline guidance report check
             controller)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()
