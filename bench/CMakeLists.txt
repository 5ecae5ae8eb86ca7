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

# The CPU time of each engine thread over the timed steps of (b) or (c): the split of the work
# between threads, which a loaded machine disturbs less than a two-thread wall time.
add_executable(winnow-thread-balance src/thread_balance.cpp)
target_link_libraries(winnow-thread-balance PRIVATE winnow::engine winnow::experiment winnow::config winnow::checkpoint CLI11::CLI11)
winnow_target_defaults(winnow-thread-balance)

# What a checkpoint of an experiment costs (bytes, gather, write, read, resume): README "Checkpoints".
add_executable(winnow-checkpoint-cost src/checkpoint_cost.cpp)
target_link_libraries(winnow-checkpoint-cost PRIVATE winnow::experiment winnow::checkpoint CLI11::CLI11)
winnow_target_defaults(winnow-checkpoint-cost)

# A smoke run of every workload (seconds on one core: N = 5000 for 2000 steps, a 0.2 m straw box
# for 1000 steps, no settling). One thread only: two OpenMP threads on a loaded 2-core CI machine
# spin at barriers and take ~10x longer (bench/RESULTS.md).
if(WINNOW_BUILD_TESTS)
  add_test(NAME bench.quick
           COMMAND winnow-bench --quick --threads 1 --trace-dir ${CMAKE_CURRENT_BINARY_DIR}/quick
                   --json ${CMAKE_CURRENT_BINARY_DIR}/quick/winnow-bench.json)
  set_tests_properties(bench.quick PROPERTIES LABELS bench SKIP_RETURN_CODE 77 TIMEOUT 120 RUN_SERIAL TRUE)
endif()
