# Helpers for modules whose files are added by several people at once: sources are globbed, so adding a
# file needs no CMake edit (CONFIGURE_DEPENDS re-globs on every build).

# rescan_glob_library(<name> GLOBS <pattern>... [EXCLUDE <regex>] DEPS ... PRIVATE_DEPS ...)
function(rescan_glob_library name)
  cmake_parse_arguments(ARG "" "EXCLUDE" "GLOBS;DEPS;PRIVATE_DEPS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${ARG_GLOBS})
  if(ARG_EXCLUDE)
    list(FILTER sources EXCLUDE REGEX "${ARG_EXCLUDE}")
  endif()
  if(NOT sources)
    message(STATUS "rescan_glob_library(${name}): no sources yet, library not defined")
    return()
  endif()
  rescan_library(${name} SOURCES ${sources} DEPS ${ARG_DEPS} PRIVATE_DEPS ${ARG_PRIVATE_DEPS})
endfunction()

# rescan_test_folder(DEPS ...): one GoogleTest binary per tests/<folder>/test_<name>.cpp, named
# test_<name>, so a half-written sibling file never breaks another test binary.
function(rescan_test_folder)
  cmake_parse_arguments(ARG "" "" "DEPS;LABELS" ${ARGN})
  file(GLOB tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
  foreach(src ${tests})
    get_filename_component(stem ${src} NAME_WE)
    rescan_test(${stem} SOURCES ${src} DEPS ${ARG_DEPS} LABELS ${ARG_LABELS})
  endforeach()
endfunction()
