# SPDX-License-Identifier: MIT
# The client's offline commands against real HDF5 archives, its tables and its result display (no bus needed).
add_executable(client_compare_tests compare_test.cpp replicates_test.cpp text_format_test.cpp analyse_test.cpp job_filter_test.cpp job_document_test.cpp)
target_link_libraries(client_compare_tests PRIVATE winnow_client GTest::gtest_main)
winnow_target_defaults(client_compare_tests)
gtest_discover_tests(client_compare_tests PROPERTIES LABELS "unit")

# A bad $WINNOW_DOMAIN is a usage error (exit 2) naming the value and the range, never domain 0
# (it was read with atoi: "abc" and "300" ran on domains 0 and 300).
foreach(bad abc 300 -1 1e3)
  add_test(NAME client_domain_env.${bad}
           COMMAND sh -c "WINNOW_DOMAIN=$1 $0 --timeout 1 list 2>&1; echo exit=$?" $<TARGET_FILE:winnow_cli> ${bad})
  set_tests_properties(client_domain_env.${bad} PROPERTIES LABELS "unit"
                       PASS_REGULAR_EXPRESSION "--domain: Value ${bad} not in range 0 to 232.*exit=2")
endforeach()

# Shell completion from the command line's own definition, exercised in bash.
add_test(NAME client_completion.bash COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/completion_test.sh $<TARGET_FILE:winnow_cli>)
set_tests_properties(client_completion.bash PROPERTIES LABELS "unit")

# One shape of the fit object across winnow-run, the bus result, eval lines and export (issue 12).
add_executable(client_fit_shape_tests fit_shape_test.cpp)
target_link_libraries(client_fit_shape_tests PRIVATE winnow_client winnow::runner winnow::server winnow::archive GTest::gtest_main)
target_include_directories(client_fit_shape_tests PRIVATE ${PROJECT_SOURCE_DIR}/server/src)  # bus.hpp's fit_sample
winnow_target_defaults(client_fit_shape_tests)
gtest_discover_tests(client_fit_shape_tests PROPERTIES LABELS "unit" DISCOVERY_TIMEOUT 60)
