# SPDX-License-Identifier: MIT
# The server's two looks inside the experiment, without DDS: a request becomes a checked config
# within the server's limits (request_mapping), and a curve becomes the summary it reports
# (job_runner's fit_record, the same as winnow-run's), which the archive keeps whole.
add_executable(server_mapping_tests mapping_test.cpp archive_test.cpp)
target_link_libraries(server_mapping_tests PRIVATE winnow::server winnow::config winnow::analysis winnow::archive hdf5::hdf5_cpp hdf5::hdf5
                      GTest::gtest_main)
target_compile_definitions(server_mapping_tests PRIVATE WINNOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
winnow_target_defaults(server_mapping_tests)
gtest_discover_tests(server_mapping_tests PROPERTIES LABELS "unit" DISCOVERY_TIMEOUT 60)
