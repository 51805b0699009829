# trajlib_dds: the DDS types generated from ../trajlib.idl and the C++ layer over Cyclone's C API
# (RAII entities, QoS, request/reply). May depend on: trajlib_records (Status), CycloneDDS.
idlc_generate(TARGET trajlib_dds_types FILES ${PROJECT_SOURCE_DIR}/idl/trajlib.idl)

add_library(trajlib_dds STATIC
  dds_status.cc
  dds_status.h
  entity.cc
  entity.h
  participant.cc
  participant.h
  qos.cc
  qos.h
  reply_routes.cc
  reply_routes.h
  request_router.cc
  request_router.h
  rpc.cc
  payload.h
  rpc_client.h
  rpc_faults.h
  rpc_server.h
  security.cc
  security.h
  server_announce.cc
  server_announce.h
  server_match.cc
  server_match.h
  service_traits.h
  services.h
  thread_priority.cc
  thread_priority.h
)
# idlc's target is an INTERFACE library carrying the generated trajlib.c: linked PRIVATE so that
# it is compiled once, here, and not again in every target that uses trajlib_dds.
target_link_libraries(trajlib_dds PUBLIC trajlib_records CycloneDDS::ddsc Threads::Threads
                                  PRIVATE trajlib_dds_types)
target_include_directories(trajlib_dds PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
trajlib_warnings(trajlib_dds)
