# The Fast DDS example client (trajlib-fastdds): built only when Fast DDS, fastddsgen and a Java
# runtime are installed (TRAJLIB_HAVE_FASTDDS, the top-level CMakeLists.txt). May depend on:
# FastDDS, trajlib_records (Status, number parsing), CLI11, nlohmann_json; no trajlib DDS code.

# fastddsgen writes trajlib.h, trajlib.cxx, trajlibPubSubTypes.h and .cxx from the whole IDL;
# they are compiled here and nowhere else (their trajlib.h is not Cyclone's: only this folder
# has the folder of these on its include path).
set(TRAJLIB_FASTDDS_GEN ${CMAKE_CURRENT_BINARY_DIR}/gen)
set(TRAJLIB_FASTDDS_GEN_FILES ${TRAJLIB_FASTDDS_GEN}/trajlib.cxx ${TRAJLIB_FASTDDS_GEN}/trajlib.h
    ${TRAJLIB_FASTDDS_GEN}/trajlibPubSubTypes.cxx ${TRAJLIB_FASTDDS_GEN}/trajlibPubSubTypes.h)
add_custom_command(
  OUTPUT ${TRAJLIB_FASTDDS_GEN_FILES}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${TRAJLIB_FASTDDS_GEN}
  COMMAND ${TRAJLIB_FASTDDSGEN} -replace -d ${TRAJLIB_FASTDDS_GEN} ${PROJECT_SOURCE_DIR}/idl/trajlib.idl
  DEPENDS ${PROJECT_SOURCE_DIR}/idl/trajlib.idl
  COMMENT "fastddsgen: Fast DDS types from idl/trajlib.idl"
  VERBATIM)
add_library(trajlib_fastdds_types STATIC ${TRAJLIB_FASTDDS_GEN_FILES})
target_include_directories(trajlib_fastdds_types PUBLIC ${TRAJLIB_FASTDDS_GEN})
target_link_libraries(trajlib_fastdds_types PUBLIC fastrtps fastcdr)

add_executable(trajlib-fastdds fastdds_main.cc policy_client.cc policy_client.h transport.cc
                               transport.h)
target_link_libraries(trajlib-fastdds PRIVATE trajlib_fastdds_types trajlib_records fastrtps
                                              CLI11::CLI11 nlohmann_json::nlohmann_json)
trajlib_warnings(trajlib-fastdds)
