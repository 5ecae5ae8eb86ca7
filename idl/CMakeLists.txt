# SPDX-License-Identifier: MIT
# The topics (winnow.idl → C by idlc) wrapped once in a STATIC library, the RAII layer over the
# Cyclone DDS C API (header-only, winnow::dds), and the JSON ↔ IDL mapping shared by server and
# client. Nothing here knows the engine.
idlc_generate(TARGET winnow_idl_generated FILES winnow.idl DEFAULT_EXTENSIBILITY appendable)

add_library(winnow_dds INTERFACE)
add_library(winnow::dds ALIAS winnow_dds)
target_include_directories(winnow_dds INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(winnow_dds INTERFACE CycloneDDS::ddsc)

add_library(winnow_idl STATIC src/topics.cpp src/json_mapping.cpp)
add_library(winnow::idl ALIAS winnow_idl)
target_link_libraries(winnow_idl PUBLIC winnow::dds nlohmann_json::nlohmann_json
                                 PRIVATE winnow_idl_generated)
# Consumers need the generated header but must not recompile the generated .c.
target_include_directories(winnow_idl PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
winnow_target_defaults(winnow_idl)
