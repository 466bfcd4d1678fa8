# Provenance for the outputs (grainfit/build_info.hpp): the version, the git commit when built
# from a checkout ("unknown" otherwise, e.g. from a tarball or without git), the build type and
# the compiler flags. Read at configure time; a commit or a checkout re-runs the configuration,
# since .git/HEAD and the branch's ref are configure dependencies.
set(GRAINFIT_GIT_COMMIT "unknown")
find_package(Git QUIET)
if(GIT_FOUND AND EXISTS "${PROJECT_SOURCE_DIR}/.git")
  execute_process(COMMAND "${GIT_EXECUTABLE}" rev-parse --short HEAD
                  WORKING_DIRECTORY "${PROJECT_SOURCE_DIR}"
                  OUTPUT_VARIABLE commit OUTPUT_STRIP_TRAILING_WHITESPACE
                  RESULT_VARIABLE rc ERROR_QUIET)
  if(rc EQUAL 0 AND NOT commit STREQUAL "")
    set(GRAINFIT_GIT_COMMIT "${commit}")
    execute_process(COMMAND "${GIT_EXECUTABLE}" diff --quiet HEAD -- WORKING_DIRECTORY "${PROJECT_SOURCE_DIR}"
                    RESULT_VARIABLE dirty ERROR_QUIET)
    if(dirty EQUAL 1)
      string(APPEND GRAINFIT_GIT_COMMIT "-modified")
    endif()
  endif()
  foreach(f HEAD)
    if(EXISTS "${PROJECT_SOURCE_DIR}/.git/${f}")
      set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/.git/${f}")
      file(READ "${PROJECT_SOURCE_DIR}/.git/${f}" head)
      if(head MATCHES "^ref: ([^\n]+)")
        set(ref "${PROJECT_SOURCE_DIR}/.git/${CMAKE_MATCH_1}")
        if(EXISTS "${ref}")
          set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${ref}")
        endif()
      endif()
    endif()
  endforeach()
endif()
set(GRAINFIT_BUILD_TYPE_TEXT "${CMAKE_BUILD_TYPE}")
if(GRAINFIT_BUILD_TYPE_TEXT STREQUAL "")
  set(GRAINFIT_BUILD_TYPE_TEXT "none")
endif()
string(TOUPPER "${CMAKE_BUILD_TYPE}" build_type_upper)
get_directory_property(options COMPILE_OPTIONS)
string(JOIN " " GRAINFIT_BUILD_FLAGS_TEXT ${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${build_type_upper}} ${options})
string(STRIP "${GRAINFIT_BUILD_FLAGS_TEXT}" GRAINFIT_BUILD_FLAGS_TEXT)
string(REPLACE "\"" "\\\"" GRAINFIT_BUILD_FLAGS_TEXT "${GRAINFIT_BUILD_FLAGS_TEXT}")
configure_file("${CMAKE_CURRENT_LIST_DIR}/build_info.hpp.in"
               "${CMAKE_CURRENT_BINARY_DIR}/generated/grainfit/build_info_generated.hpp" @ONLY)
