# SPDX-License-Identifier: MIT
# winnow-run's output: the JSON lines it writes for a finished run.
add_executable(runner_tests result_lines_test.cpp)
target_link_libraries(runner_tests PRIVATE winnow::runner GTest::gtest_main)
winnow_target_defaults(runner_tests)
gtest_discover_tests(runner_tests PROPERTIES LABELS "unit" DISCOVERY_TIMEOUT 60)

# winnow-run SIGKILLed at random moments and resumed from its checkpoints (--checkpoint, --resume).
add_test(NAME runner_checkpoint_kill COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_checkpoint_kill.sh)
set_tests_properties(runner_checkpoint_kill PROPERTIES LABELS "unit" TIMEOUT 300
  ENVIRONMENT "WINNOW_RUN=$<TARGET_FILE:winnow-run>")

# -o and --checkpoint on a FIFO (not replaced by a regular file; the checkpoint refused), and -o
# into a missing folder (exit 4).
add_test(NAME runner_output_targets COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_output_targets.sh)
set_tests_properties(runner_output_targets PROPERTIES LABELS "unit" TIMEOUT 120
  ENVIRONMENT "WINNOW_RUN=$<TARGET_FILE:winnow-run>")
