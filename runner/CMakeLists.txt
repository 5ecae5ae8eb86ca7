# SPDX-License-Identifier: MIT
# winnow-run: the engine alone (no service), for the benchmarks and quick experiments.
add_library(winnow_runner src/runner.cpp)
add_library(winnow::runner ALIAS winnow_runner)
target_include_directories(winnow_runner PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(winnow_runner PUBLIC winnow::config winnow::analysis PRIVATE winnow::checkpoint CLI11::CLI11)
target_compile_definitions(winnow_runner PRIVATE WINNOW_VERSION="${PROJECT_VERSION}")
winnow_target_defaults(winnow_runner)

add_executable(winnow-run src/main.cpp)
target_link_libraries(winnow-run PRIVATE winnow::runner)
winnow_target_defaults(winnow-run)
