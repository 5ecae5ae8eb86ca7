# SPDX-License-Identifier: MIT
# winnow-bench: the fixed benchmark workloads of issue 2 (a plain executable that prints a table;
# whole shaking periods are timed, which Google Benchmark's adaptive iteration count would not do).
# The anchors' inputs (../shared/bench/inputs) are read at run time, never copied into the tree.
set(WINNOW_BENCH_INPUTS_DIR "${PROJECT_SOURCE_DIR}/../shared/bench/inputs"
    CACHE PATH "Folder with the anchor benchmark's state_5000.txt and state_20000.txt")

add_executable(winnow-bench
  src/main.cpp
  src/measure.cpp
  src/sphere_box.cpp
  src/straw_bed.cpp
)
target_link_libraries(winnow-bench PRIVATE winnow::engine winnow::experiment CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_definitions(winnow-bench PRIVATE WINNOW_BENCH_INPUTS_DIR="${WINNOW_BENCH_INPUTS_DIR}")
winnow_target_defaults(winnow-bench)
