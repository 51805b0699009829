# trajlib_records: the domain records (records.proto) and Status; no DDS.
protobuf_generate_cpp(TRAJLIB_PROTO_SRCS TRAJLIB_PROTO_HDRS records.proto)

add_library(trajlib_records STATIC
  parse_number.cc
  parse_number.h
  plural.h
  segment_id.h
  status.cc
  status.h
  utf8.h
  ${TRAJLIB_PROTO_SRCS}
  ${TRAJLIB_PROTO_HDRS}
)
# Generated records.pb.h is included as "records.pb.h"; our headers as "idl/status.h".
target_include_directories(trajlib_records PUBLIC ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(trajlib_records PUBLIC protobuf::libprotobuf)
set_source_files_properties(status.cc PROPERTIES COMPILE_OPTIONS "-Wall;-Wextra")

add_subdirectory(dds)
