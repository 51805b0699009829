# drivers/dog/io: point-cloud import (PCD, PLY) and export (PCD), run traces.
trajlib_test(dog_io_tests SOURCES point_cloud_io_test.cc run_trace_test.cc
             LIBS trajlib_dog_io nlohmann_json::nlohmann_json)
