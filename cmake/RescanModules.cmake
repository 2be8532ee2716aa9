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
# NO_LEAK_CHECK <regex>: test binaries whose name matches run without LeakSanitizer (see rescan_test).
function(rescan_test_folder)
  cmake_parse_arguments(ARG "" "NO_LEAK_CHECK" "DEPS;LABELS" ${ARGN})
  file(GLOB tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
  foreach(src ${tests})
    get_filename_component(stem ${src} NAME_WE)
    set(leak "")
    if(ARG_NO_LEAK_CHECK AND stem MATCHES "${ARG_NO_LEAK_CHECK}")
      set(leak NO_LEAK_CHECK)
    endif()
    rescan_test(${stem} SOURCES ${src} DEPS ${ARG_DEPS} LABELS ${ARG_LABELS} ${leak})
  endforeach()
endfunction()
