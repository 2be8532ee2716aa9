# One library per module; dependencies flow one way:
#   core <- points <- io <- store <- {spatial, eval, synth} <- cli
foreach(module core points io store spatial eval synth cli)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
