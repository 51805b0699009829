# trajlib: a library server for robot behaviours (policies from stored trajectories, Stolle 2008).
cmake_minimum_required(VERSION 3.25)
project(trajlib VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

# Every executable lands in build/bin/.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(TRAJLIB_WERROR "Treat warnings in trajlib's own targets as errors" OFF)
option(TRAJLIB_BUILD_TESTS "Build the unit and integration tests" ON)
option(TRAJLIB_BUILD_BENCH "Build the benchmarks (tests/bench)" ON)
option(TRAJLIB_BUILD_EXPERIMENTS "Build the experiment programs (tests/experiments)" ON)
# The libFuzzer targets (tests/fuzz/fuzz-*): clang only. Every target of the build is then
# compiled with ASan, UBSan and libFuzzer's coverage (a build directory of its own: deploy/fuzz).
option(TRAJLIB_FUZZ "Build the libFuzzer targets with ASan and UBSan (clang; tests/fuzz)" OFF)
if(TRAJLIB_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang" OR NOT CMAKE_C_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "TRAJLIB_FUZZ needs clang (libFuzzer): configure a fresh build directory "
                        "with -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ (deploy/fuzz does)")
  endif()
  set(TRAJLIB_SANITIZE -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                       -fno-omit-frame-pointer)
  add_compile_options(${TRAJLIB_SANITIZE})
  add_link_options(-fsanitize=address,undefined)
endif()

# One find_package per dependency.
find_package(CycloneDDS REQUIRED)
find_package(Protobuf REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(nanoflann REQUIRED)
find_package(ompl REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)  # pictures (trajlib render)
pkg_check_modules(PQXX REQUIRED IMPORTED_TARGET libpqxx)  # the PostgreSQL store (storage/)
# The metrics endpoint (trajlib-server --metrics-port). Debian's libcpp-httplib-dev ships the
# header with its implementation compiled into libcpp-httplib.so; its .pc file gives the
# defines the library was built with, which the header's classes depend on.
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
find_package(mujoco REQUIRED)  # LittleDog world, maze hardware stand-in
find_package(fcl REQUIRED)     # LittleDog virtual bumpers (appendix E)
find_package(PCL 1.12 REQUIRED COMPONENTS common io filters kdtree)  # terrain scans
if(TRAJLIB_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
# Optional: the Fast DDS example client (clients/fastdds), built when Fast DDS, its IDL compiler
# fastddsgen and a Java runtime (fastddsgen runs on one) are all installed; nothing else needs them.
option(TRAJLIB_FASTDDS "Build clients/fastdds when Fast DDS and fastddsgen are installed" ON)
set(TRAJLIB_HAVE_FASTDDS OFF)
if(TRAJLIB_FASTDDS)
  find_package(fastcdr QUIET)
  find_package(fastrtps QUIET)
  find_program(TRAJLIB_FASTDDSGEN fastddsgen)
  find_program(TRAJLIB_JAVA java)
  if(fastcdr_FOUND AND fastrtps_FOUND AND TRAJLIB_FASTDDSGEN AND TRAJLIB_JAVA)
    set(TRAJLIB_HAVE_FASTDDS ON)
    message(STATUS "Fast DDS ${fastrtps_VERSION}: building clients/fastdds (trajlib-fastdds)")
  else()
    message(STATUS "Fast DDS, fastddsgen or java not found: clients/fastdds is not built")
  endif()
endif()

# Warnings on our targets only (generated code and third-party headers are left alone).
function(trajlib_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wno-missing-field-initializers)
  if(TRAJLIB_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

add_subdirectory(idl)
add_subdirectory(storage)
add_subdirectory(drivers)
add_subdirectory(server)
add_subdirectory(clients)

# Tests, experiments and benchmarks (each behind its option above).
if(TRAJLIB_BUILD_TESTS)
  enable_testing()
endif()
add_subdirectory(tests)

# Installation and the Debian package (deploy/package).
include(cmake/Packaging.cmake)
