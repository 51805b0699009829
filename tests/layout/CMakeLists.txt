# The layout check: every target's link dependencies (from CMake's --graphviz of this build tree)
# and every #include line against the allowed table, dependencies.md (the README shows it).
# Not trajlib_test(): its tests run CMake on the build tree, so they hold a lock that keeps two
# of them (ctest -j) from doing so at once.
add_executable(layout_tests dependency_check_test.cc)
target_link_libraries(layout_tests PRIVATE GTest::gtest GTest::gtest_main)
target_compile_definitions(layout_tests PRIVATE TRAJLIB_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                TRAJLIB_BUILD_DIR="${CMAKE_BINARY_DIR}"
                                                TRAJLIB_CMAKE_COMMAND="${CMAKE_COMMAND}")
trajlib_warnings(layout_tests)
set_target_properties(layout_tests PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin/tests)
gtest_discover_tests(layout_tests DISCOVERY_TIMEOUT 30 PROPERTIES RESOURCE_LOCK trajlib_build_tree)
