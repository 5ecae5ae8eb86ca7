# SPDX-License-Identifier: MIT
# The IDL's crop and settings members against experiment/.../fields.hpp (the two lists that must
# both exist), through the JSON mapping the server and the client use.
add_executable(idl_field_list_tests field_list_test.cpp integer_mapping_test.cpp)
target_link_libraries(idl_field_list_tests PRIVATE winnow::idl winnow::config GTest::gtest_main)
winnow_target_defaults(idl_field_list_tests)
gtest_discover_tests(idl_field_list_tests PROPERTIES LABELS "unit" DISCOVERY_TIMEOUT 60)
