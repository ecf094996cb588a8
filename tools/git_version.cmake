# Writes the version source (src/common/version.cpp.in -> OUTPUT) with the project version and the
# checkout's `git describe`. Run at configure time and before every build of the library (the
# esvo_version target), so that a build reports the commit it was built from, not the one its build
# directory was configured at; configure_file rewrites OUTPUT only when its content changes.
#   cmake -DSOURCE_DIR=<checkout> -DPROJECT_VERSION=<x.y.z> -DOUTPUT=<file> -P tools/git_version.cmake
execute_process(COMMAND git describe --always --dirty --tags
                WORKING_DIRECTORY ${SOURCE_DIR}
                OUTPUT_VARIABLE ESVO_GIT_DESCRIBE OUTPUT_STRIP_TRAILING_WHITESPACE
                ERROR_QUIET RESULT_VARIABLE _git_rc)
if(NOT _git_rc EQUAL 0 OR ESVO_GIT_DESCRIBE STREQUAL "")
  set(ESVO_GIT_DESCRIBE "unknown")
endif()
configure_file(${SOURCE_DIR}/src/common/version.cpp.in ${OUTPUT} @ONLY)
