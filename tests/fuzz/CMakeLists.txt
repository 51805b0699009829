# The fuzz targets (README.md here): one entry function per decoder in trajlib_fuzz_decoders
# (the file formats and records) and trajlib_fuzz_handlers (the server's handlers), shared by the libFuzzer programs fuzz-* (TRAJLIB_FUZZ, clang, ASan + UBSan) and by
# fuzz_corpus_tests (every test build), which feeds each corpus and fixed crash to the same
# entry functions.
add_library(trajlib_fuzz_decoders STATIC
  fuzz_entries.h
  fuzz_json_files.cc
  fuzz_maze.cc
  fuzz_records.cc
  fuzz_recording.cc
  fuzz_require.h
  fuzz_terrain.cc
)
target_include_directories(trajlib_fuzz_decoders PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(trajlib_fuzz_decoders PRIVATE trajlib_storage trajlib_cli trajlib_dog_io
                      trajlib_dog_sim trajlib_dog trajlib_maze_driver trajlib_records
                      protobuf::libprotobuf)
trajlib_warnings(trajlib_fuzz_decoders)

add_library(trajlib_fuzz_handlers STATIC fuzz_entries.h fuzz_handlers.cc fuzz_input.h)
target_include_directories(trajlib_fuzz_handlers PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(trajlib_fuzz_handlers PRIVATE trajlib_service trajlib_storage trajlib_dds
                      trajlib_dog trajlib_records spdlog::spdlog)
trajlib_warnings(trajlib_fuzz_handlers)

# fuzz-NAME: libFuzzer's main around entry function ENTRY of library LIB (fuzz_main.cc).
set(TRAJLIB_FUZZERS
  "records:FuzzRecords:decoders" "maze-csv:FuzzMazeCsv:decoders"
  "maze-board-json:FuzzMazeBoardJson:decoders" "terrain-pcd:FuzzTerrainPcd:decoders"
  "terrain-ply:FuzzTerrainPly:decoders" "demo-recording:FuzzDemoRecording:decoders"
  "json-files:FuzzJsonFiles:decoders"
  "handlers:FuzzHandlers:handlers")
if(TRAJLIB_FUZZ)
  foreach(pair IN LISTS TRAJLIB_FUZZERS)
    string(REPLACE ":" ";" parts "${pair}")
    list(GET parts 0 name)
    list(GET parts 1 entry)
    list(GET parts 2 lib)
    add_executable(fuzz-${name} fuzz_main.cc)
    target_compile_definitions(fuzz-${name} PRIVATE TRAJLIB_FUZZ_ENTRY=${entry})
    target_link_libraries(fuzz-${name} PRIVATE trajlib_fuzz_${lib})
    target_link_options(fuzz-${name} PRIVATE -fsanitize=fuzzer)
    trajlib_warnings(fuzz-${name})
    set_target_properties(fuzz-${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY
                                                  ${CMAKE_BINARY_DIR}/bin/fuzz)
  endforeach()
endif()

if(TRAJLIB_BUILD_TESTS)
  trajlib_test(fuzz_corpus_tests SOURCES fuzz_corpus_test.cc LIBS trajlib_fuzz_decoders trajlib_fuzz_handlers)
endif()
