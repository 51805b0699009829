# tests/: unit tests (unit/ mirrors the source folders: the tests of server/maze are in
# unit/server/maze), integration tests (real processes over loopback DDS), the layout check
# (layout/: the allowed dependencies), experiment programs (experiments/) and benchmarks
# (bench/). Experiments and benchmarks are programs, never registered with ctest.
if(TRAJLIB_BUILD_TESTS)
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
  add_subdirectory(layout)
endif()
# The integration tests run exp-maze-learning: experiments are built whenever tests are.
if(TRAJLIB_BUILD_EXPERIMENTS OR TRAJLIB_BUILD_TESTS)
  add_subdirectory(experiments)
endif()
# The fuzz entry functions: their corpus test in every test build, the fuzzers with TRAJLIB_FUZZ.
if(TRAJLIB_BUILD_TESTS OR TRAJLIB_FUZZ)
  add_subdirectory(fuzz)
endif()
if(TRAJLIB_BUILD_BENCH)
  add_subdirectory(bench)
endif()
