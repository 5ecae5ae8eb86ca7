# SPDX-License-Identifier: MIT
add_executable(config_tests experiment_json_test.cpp untrusted_text_test.cpp decode_limits_test.cpp)
target_link_libraries(config_tests PRIVATE winnow::config GTest::gtest_main)
target_compile_definitions(config_tests PRIVATE WINNOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
winnow_target_defaults(config_tests)
gtest_discover_tests(config_tests PROPERTIES LABELS "unit")
