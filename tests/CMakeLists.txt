# Unit tests (one file per source file, mirroring the components), integration tests (real
# processes over loopback DDS) and benchmarks (not run by ctest).
include(GoogleTest)

# trajlib_test(NAME SOURCES a.cc b.cc LIBS lib1 lib2): one GoogleTest executable, registered
# test by test with ctest.
function(trajlib_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE TRAJLIB_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             TRAJLIB_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
  trajlib_warnings(${name})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin/tests)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 30 PROPERTIES ENVIRONMENT
    "TRAJLIB_BIN=${CMAKE_BINARY_DIR}/bin;TRAJLIB_SOURCE=${PROJECT_SOURCE_DIR}")
endfunction()

add_subdirectory(unit)
add_subdirectory(integration)
if(TRAJLIB_BUILD_BENCH)
  add_subdirectory(bench)
endif()
