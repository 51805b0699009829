// The fuzz targets' entry functions, one per decoder (README.md here). Each takes any bytes,
// decodes them as its decoder's input the way trajlib does, and returns 0: a refused input is
// an answer, not a failure. A crash, a sanitizer report or an abort in one of them is a bug of
// the decoder (or of the checks after it). The libFuzzer programs (fuzz_main.cc) and the corpus
// test (fuzz_corpus_test.cc) call the same functions.
//
// Thread-compatible: one call at a time per process (FuzzHandlers keeps one store).
#pragma once

#include <cstddef>
#include <cstdint>

namespace trajlib::fuzz {

/// A protobuf record of records.proto the store or the wire decodes, chosen by data[0] (modulo
/// the number of kinds, fuzz_records.cc), parsed from the rest and run through the checks the
/// server applies to it (storage's Validate*, dog::TerrainFromRecord, RecordingFromRecord,
/// TrajectoryBehaviours, ...).
int FuzzRecords(const uint8_t* data, size_t size);
/// The maze CSV of `trajlib import` (cli::ParseMazeCsv); a parsed file is written back
/// (WriteMazeCsv) and parsed again.
int FuzzMazeCsv(const uint8_t* data, size_t size);
/// A maze board's JSON (maze::ParseLayout); a parsed layout is written back (LayoutToJson) and
/// parsed again.
int FuzzMazeBoardJson(const uint8_t* data, size_t size);
/// A PCD file (dog::LoadPointCloud through PCL, then RasterizePoints), as `trajlib terrain
/// import` reads one.
int FuzzTerrainPcd(const uint8_t* data, size_t size);
/// A PLY file, as FuzzTerrainPcd.
int FuzzTerrainPly(const uint8_t* data, size_t size);
/// A LittleDog demonstration recording CSV (dog::ReadRecordingCsv, then the record the client
/// sends: RecordingToRecord / RecordingFromRecord).
int FuzzDemoRecording(const uint8_t* data, size_t size);
/// A JSON file a command line reads, data[0] choosing the format (modulo 4, fuzz_json_files.cc):
/// a joystick script (dog::sim::ParseDemoScript), a dog run trace (dog::ParseDogRunTrace), maze
/// trial traces (maze::ParseTraces), exp-dp-transfer results (cli::TransferCurvesFromJson). One
/// that parses and has a writer is written back, and must parse again to the same text; a script
/// of at most a minute is then checked and played by dog::sim::DemoPlayer on flat ground.
int FuzzJsonFiles(const uint8_t* data, size_t size);
/// A request sample of one service (data[0] picks it: fuzz_handlers.cc) built from the bytes and
/// handed to its handler as trajlib-server's RpcServer would after DDS deserialisation, on a
/// store in a temporary directory holding a maze library, a terrain and a dog step library.
/// The store is put back as it was after every request that changed it, so each input starts
/// from the same state.
int FuzzHandlers(const uint8_t* data, size_t size);

}  // namespace trajlib::fuzz
