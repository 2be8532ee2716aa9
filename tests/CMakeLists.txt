# Test support: fixtures built in code (boxes, rooms, known poses, seeded noise) and temporary folders.
add_library(rescan_test_support STATIC support/fixtures.cpp)
target_include_directories(rescan_test_support PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rescan_test_support PUBLIC rescan_core GTest::gtest)
rescan_warnings(rescan_test_support)

# Tests mirror the source folders: tests/<module>/test_<file>.cpp.
foreach(module core points io store spatial eval synth gpu kernels vdb render propose arrange transfer pipeline cli hostile fuzz)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
