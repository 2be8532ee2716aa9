# One library per module; dependencies flow one way:
#   core <- points <- io <- store <- {spatial, eval, synth};  core <- gpu
# engine/pipeline and engine/cli are added from the top level, after kernels/, vdb/ and render/.
foreach(module core points io store spatial eval synth gpu)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
