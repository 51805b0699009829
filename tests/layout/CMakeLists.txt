# The layout check: every target's link dependencies (from CMake's --graphviz of this build tree)
# and every #include line against the allowed table, dependencies.md (the README shows it).
trajlib_test(layout_tests SOURCES dependency_check_test.cc LIBS)
target_compile_definitions(layout_tests PRIVATE TRAJLIB_BUILD_DIR="${CMAKE_BINARY_DIR}"
                                                TRAJLIB_CMAKE_COMMAND="${CMAKE_COMMAND}")
