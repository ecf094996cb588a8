cmake_minimum_required(VERSION 3.25)
project(esvo VERSION 0.1.0 LANGUAGES C CXX)

# ---------------------------------------------------------------------------------------------
# Options
option(ESVO_BUILD_TESTS "Build the GoogleTest suite" ON)
option(ESVO_BUILD_BENCH "Build the Google Benchmark programs" ON)
# ESVO_SANITIZE: OFF, address (AddressSanitizer + UndefinedBehaviorSanitizer; ON means the same) or
# thread (ThreadSanitizer).
set(ESVO_SANITIZE OFF CACHE STRING "Sanitizer build: OFF, address (= ON: ASan + UBSan) or thread (TSan)")
set_property(CACHE ESVO_SANITIZE PROPERTY STRINGS OFF ON address thread)
string(TOLOWER "${ESVO_SANITIZE}" _esvo_sanitize)
if(_esvo_sanitize STREQUAL "on" OR _esvo_sanitize STREQUAL "true" OR _esvo_sanitize STREQUAL "1")
  set(_esvo_sanitize address)
elseif(_esvo_sanitize STREQUAL "false" OR _esvo_sanitize STREQUAL "0" OR _esvo_sanitize STREQUAL "")
  set(_esvo_sanitize off)
endif()
if(NOT _esvo_sanitize MATCHES "^(off|address|thread)$")
  message(FATAL_ERROR "ESVO_SANITIZE must be OFF, ON, address or thread (got '${ESVO_SANITIZE}')")
endif()
set(ESVO_SANITIZER ${_esvo_sanitize})
option(ESVO_WERROR "Treat warnings as errors" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# ---------------------------------------------------------------------------------------------
# Dependencies: Debian 12 packages only (tools/setup.sh installs them)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
# imgcodecs only for the tests (they decode the debug-frame PNGs with it): the library writes PNGs
# itself (src/app/png.hpp says why) and links only these.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
set(ESVO_OPENCV_LIBS opencv_core opencv_imgproc opencv_calib3d)
find_package(ZLIB REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(Threads REQUIRED)

# ---------------------------------------------------------------------------------------------
# Version and git describe: written at configure time and again before every build of the library
# (target esvo_version), so that outputs name the commit a binary was built from
set(ESVO_VERSION_CPP ${CMAKE_CURRENT_BINARY_DIR}/generated/version.cpp)
set(ESVO_VERSION_ARGS -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR} -DPROJECT_VERSION=${PROJECT_VERSION}
                      -DOUTPUT=${ESVO_VERSION_CPP} -P ${CMAKE_CURRENT_SOURCE_DIR}/tools/git_version.cmake)
execute_process(COMMAND ${CMAKE_COMMAND} ${ESVO_VERSION_ARGS})
add_custom_target(esvo_version COMMAND ${CMAKE_COMMAND} ${ESVO_VERSION_ARGS} BYPRODUCTS ${ESVO_VERSION_CPP}
                  COMMENT "git describe -> generated/version.cpp" VERBATIM)

# ---------------------------------------------------------------------------------------------
# Compiler flags (never fast-math, never -march=native: results must not depend on the machine)
# -Wno-array-bounds: GCC 12 reports false positives inside libstdc++ maps used by nlohmann-json at -O2
# (GCC bug 107138); real out-of-bounds accesses are caught by the ESVO_SANITIZE build.
# -Wno-psabi: GCC notes that vector-typed parameters changed ABI in GCC 4.6; ours are internal helpers.
set(ESVO_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wno-array-bounds -Wno-psabi)
if(ESVO_WERROR)
  list(APPEND ESVO_WARNINGS -Werror)
endif()
if(ESVO_SANITIZER STREQUAL "address")
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
elseif(ESVO_SANITIZER STREQUAL "thread")
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()

# ---------------------------------------------------------------------------------------------
# The library: one target, visible modules (include/esvo/<module>, src/<module>)
set(ESVO_MODULES common geometry frontend estimation pipeline io config sim eval app)
set(ESVO_SOURCES ${ESVO_VERSION_CPP})
foreach(module IN LISTS ESVO_MODULES)
  file(GLOB _module_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/${module}/*.cpp
       ${CMAKE_CURRENT_SOURCE_DIR}/src/${module}/kernels/*.cpp)
  list(APPEND ESVO_SOURCES ${_module_sources})
endforeach()

add_library(esvo STATIC ${ESVO_SOURCES})
add_dependencies(esvo esvo_version)
target_include_directories(esvo PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_options(esvo PRIVATE ${ESVO_WARNINGS} -ffp-contract=off)
target_compile_definitions(esvo PUBLIC JSON_DIAGNOSTICS=1
                           ESVO_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(esvo
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json spdlog::spdlog fmt::fmt
  PRIVATE ${ESVO_OPENCV_LIBS} HDF5::HDF5 ZLIB::ZLIB yaml-cpp Threads::Threads)
target_include_directories(esvo SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

# ---------------------------------------------------------------------------------------------
# The thin command-line tool
file(GLOB ESVO_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/cli/*.cpp)
list(FILTER ESVO_CLI_SOURCES EXCLUDE REGEX ".*/main\\.cpp$")
add_library(esvo_cli_lib STATIC ${ESVO_CLI_SOURCES})
target_include_directories(esvo_cli_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_options(esvo_cli_lib PRIVATE ${ESVO_WARNINGS})
target_link_libraries(esvo_cli_lib PUBLIC esvo CLI11::CLI11)

add_executable(esvo-cli src/cli/main.cpp)
target_compile_options(esvo-cli PRIVATE ${ESVO_WARNINGS})
target_link_libraries(esvo-cli PRIVATE esvo_cli_lib)

# ---------------------------------------------------------------------------------------------
if(ESVO_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
