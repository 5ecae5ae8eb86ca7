# SPDX-License-Identifier: MIT
# The server's two looks inside the experiment, without DDS: a request becomes a checked config
# within the server's limits (request_mapping), and a curve becomes the summary it reports
# (job_runner's fit_record, the same as winnow-run's), which the archive keeps whole.
add_executable(server_mapping_tests mapping_test.cpp archive_test.cpp journal_test.cpp archive_fault_test.cpp)
target_link_libraries(server_mapping_tests PRIVATE winnow::server winnow::config winnow::analysis winnow::archive hdf5::hdf5_cpp hdf5::hdf5
                      GTest::gtest_main)
target_compile_definitions(server_mapping_tests PRIVATE WINNOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
winnow_target_defaults(server_mapping_tests)
gtest_discover_tests(server_mapping_tests PROPERTIES LABELS "unit" DISCOVERY_TIMEOUT 60)

# The one HDF5 thread's hand-over of values and exceptions (archive_thread.hpp); under the tsan
# preset, that an exception is never freed on the archive thread after the waiter read it.
add_executable(server_archive_thread_test archive_thread_test.cpp)
target_link_libraries(server_archive_thread_test PRIVATE winnow::server GTest::gtest_main)
winnow_target_defaults(server_archive_thread_test)
gtest_discover_tests(server_archive_thread_test PROPERTIES LABELS "unit" DISCOVERY_TIMEOUT 60)

# The fuzz harness of archive reading (issue 10): 300 seeded mutated archives in CI, each must
# give a clean error or a coherent result; run it under the asan preset (ASan + UBSan) to
# catch reads past a buffer. `archive_fuzz N SEED` for more.
add_executable(archive_fuzz archive_fuzz.cpp)
target_link_libraries(archive_fuzz PRIVATE winnow::archive hdf5::hdf5_cpp hdf5::hdf5)
winnow_target_defaults(archive_fuzz)
add_test(NAME archive_fuzz COMMAND archive_fuzz 300 1)
set_tests_properties(archive_fuzz PROPERTIES LABELS "fuzz" TIMEOUT 300
  ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan-hdf5.supp")

# The decoding paths under mutation (issue 10): JSON → experiment, JSON → IDL → JSON → experiment
# and IDL → JSON → experiment through the server's admission, seeded from examples/. Label fuzz;
# run it under the asan preset for its sanitizers (README "Testing"). WINNOW_FUZZ_INPUTS sets a
# longer run.
add_executable(decode_fuzz decode_fuzz.cpp)
target_include_directories(decode_fuzz PRIVATE ${PROJECT_SOURCE_DIR}/server/src)
target_link_libraries(decode_fuzz PRIVATE winnow::server winnow::idl winnow::config winnow::archive spdlog::spdlog)
target_compile_definitions(decode_fuzz PRIVATE WINNOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
winnow_target_defaults(decode_fuzz)
add_test(NAME fuzz_decode COMMAND decode_fuzz 3000 1)
set_tests_properties(fuzz_decode PROPERTIES LABELS "fuzz" TIMEOUT 300)
