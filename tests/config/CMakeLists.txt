# SPDX-License-Identifier: MIT
add_executable(config_tests experiment_json_test.cpp field_reference_test.cpp untrusted_text_test.cpp decode_limits_test.cpp)
target_link_libraries(config_tests PRIVATE winnow::config GTest::gtest_main)
target_compile_definitions(config_tests PRIVATE WINNOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
winnow_target_defaults(config_tests)
gtest_discover_tests(config_tests PROPERTIES LABELS "unit")

# The JSON Schema of docs/ against an independent validator (python3-jsonschema) and the shipped files.
add_test(NAME FieldReference.SchemaPassesTheShippedFilesAndFailsBadOnes
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_schema.py ${PROJECT_SOURCE_DIR})
set_tests_properties(FieldReference.SchemaPassesTheShippedFilesAndFailsBadOnes PROPERTIES LABELS "unit" TIMEOUT 60)
