# Test executables: one per module (tests/unit/<module>_<topic>_test.cpp) and one for the integration
# tests, so that link time stays low on 2 cores. Labels: unit, integration, slow, thresholds.
find_package(GTest REQUIRED)
include(GoogleTest)

# ZLIB (found by the top level): tests/support/test_data.cpp unpacks the gzip-compressed tables of tests/data/.
set(ESVO_TEST_DATA_DIR "${PROJECT_BINARY_DIR}/testdata" CACHE PATH "Cache of generated test sequences")

function(esvo_test_target name label)
  set(sources ${ARGN})
  add_executable(${name} ${sources})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests ${PROJECT_SOURCE_DIR}/src)
  target_compile_options(${name} PRIVATE ${ESVO_WARNINGS})
  target_compile_definitions(${name} PRIVATE
    ESVO_TEST_SOURCE_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
    ESVO_TEST_DATA_DIR="${ESVO_TEST_DATA_DIR}"
    ESVO_CLI_PATH="$<TARGET_FILE:esvo-cli>")
  target_link_libraries(${name} PRIVATE esvo esvo_cli_lib GTest::gtest GTest::gmock GTest::gtest_main
                        HDF5::HDF5 ZLIB::ZLIB ${OpenCV_LIBS})
  add_dependencies(${name} esvo-cli)
  set(_env "")
  if(ESVO_SANITIZER STREQUAL "address")
    set(_env ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp:fast_unwind_on_malloc=0")
  elseif(ESVO_SANITIZER STREQUAL "thread")
    set(_env ENVIRONMENT
             "TSAN_OPTIONS=halt_on_error=1:second_deadlock_stack=1:suppressions=${CMAKE_CURRENT_SOURCE_DIR}/tsan.supp")
  endif()
  # `*Child.*` tests are the child halves of tests that start the binary again in a crafted
  # environment; they are not tests of their own.
  gtest_discover_tests(${name} TEST_FILTER "-*Child.*" PROPERTIES LABELS "${label}" ${_env} DISCOVERY_TIMEOUT 60)
endfunction()

file(GLOB _support_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cpp)
foreach(module IN LISTS ESVO_MODULES ITEMS cli)
  file(GLOB _unit_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/${module}_*_test.cpp)
  if(_unit_sources)
    esvo_test_target(esvo_${module}_tests unit ${_unit_sources} ${_support_sources})
  endif()
endforeach()

file(GLOB _integration_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/integration/*_test.cpp)
if(_integration_sources)
  esvo_test_target(esvo_integration_tests integration ${_integration_sources} ${_support_sources})
endif()

if(ESVO_BUILD_BENCH)
  find_package(benchmark QUIET)
  file(GLOB _bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*_bench.cpp)
  # Benchmarks link neither gtest nor the CLI: leave out the in-process CLI runner.
  set(_bench_support_sources ${_support_sources})
  list(FILTER _bench_support_sources EXCLUDE REGEX ".*/cli_runner\\.cpp$")
  if(benchmark_FOUND)
    foreach(src IN LISTS _bench_sources)
      get_filename_component(_name ${src} NAME_WE)
      add_executable(${_name} ${src} ${_bench_support_sources})
      target_include_directories(${_name} PRIVATE ${PROJECT_SOURCE_DIR}/tests ${PROJECT_SOURCE_DIR}/src)
      target_compile_definitions(${_name} PRIVATE ESVO_TEST_SOURCE_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
                                 ESVO_TEST_DATA_DIR="${ESVO_TEST_DATA_DIR}" ESVO_CLI_PATH="$<TARGET_FILE:esvo-cli>")
      # tests/support/cli_runner.cpp is part of the support sources: it needs the CLI library and gtest.
      target_link_libraries(${_name} PRIVATE esvo esvo_cli_lib benchmark::benchmark GTest::gtest HDF5::HDF5
                            ZLIB::ZLIB)
    endforeach()
  endif()
endif()

# The C++ sources follow .clang-format (tools/format.sh --check lists the files that differ).
add_test(NAME format_check COMMAND ${PROJECT_SOURCE_DIR}/tools/format.sh --check)
set_tests_properties(format_check PROPERTIES LABELS unit)
