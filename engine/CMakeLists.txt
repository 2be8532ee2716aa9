# One library per module; dependencies flow one way (the floors are drawn in the top-level CMakeLists.txt):
#   core <- {points, io, spatial, gpu};  io <- store <- eval;  spatial <- synth
# engine/pipeline and engine/cli are added from the top level, after kernels/, vdb/ and render/.
foreach(module core points io store spatial eval synth gpu)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
