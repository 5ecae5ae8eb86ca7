# SPDX-License-Identifier: MIT
# The JSON edge: experiment files and crop sets → validated experiment::ExperimentConfig.
add_library(winnow_config src/experiment_json.cpp src/field_reference.cpp src/untrusted_text.cpp)
add_library(winnow::config ALIAS winnow_config)
target_include_directories(winnow_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(winnow_config PUBLIC winnow::experiment nlohmann_json::nlohmann_json)
winnow_target_defaults(winnow_config)
