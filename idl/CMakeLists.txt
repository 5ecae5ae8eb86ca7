# SPDX-License-Identifier: MIT
# The topics (winnow.idl → C by idlc) wrapped once in a STATIC library, the RAII layer over the
# Cyclone DDS C API (header-only, winnow::dds), and the JSON ↔ IDL mapping shared by server and
# client. Nothing here knows the engine.
idlc_generate(TARGET winnow_idl_generated FILES winnow.idl DEFAULT_EXTENSIBILITY appendable)

add_library(winnow_dds INTERFACE)
add_library(winnow::dds ALIAS winnow_dds)
target_include_directories(winnow_dds INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(winnow_dds INTERFACE CycloneDDS::ddsc)

# The crop and settings members of winnow.idl as a field walk, like experiment/.../fields.hpp for
# the C++ structs: the JSON ↔ IDL mapping walks it, so the IDL is its only list of those fields
# (tests/idl/field_list_test.cpp fails when it and fields.hpp differ).
include(cmake/idl_fields.cmake)
winnow_generate_idl_fields(${CMAKE_CURRENT_SOURCE_DIR}/winnow.idl
                           ${CMAKE_CURRENT_BINARY_DIR}/winnow/msg/idl_fields.hpp
                           CropProperties ExperimentSettings)

add_library(winnow_idl STATIC src/topics.cpp src/json_mapping.cpp)
add_library(winnow::idl ALIAS winnow_idl)
target_link_libraries(winnow_idl PUBLIC winnow::dds nlohmann_json::nlohmann_json
                                 PRIVATE winnow_idl_generated winnow::analysis)
# Consumers need the generated header but must not recompile the generated .c.
target_include_directories(winnow_idl PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
winnow_target_defaults(winnow_idl)
