# SPDX-License-Identifier: MIT
# The experiment's own rules, without running it: validation once, the body count, the field walk.
add_executable(experiment_tests validation_test.cpp fields_test.cpp bed_state_test.cpp fill_test.cpp)
target_link_libraries(experiment_tests PRIVATE winnow::experiment GTest::gtest_main)
winnow_target_defaults(experiment_tests)
gtest_discover_tests(experiment_tests PROPERTIES LABELS "unit" DISCOVERY_TIMEOUT 60)

# Checkpoints of a run (experiment.hpp "Checkpoints", archive/checkpoint.hpp): resumed runs equal
# the uninterrupted one bit for bit; damaged or foreign checkpoints (records and files) are refused.
add_executable(experiment_checkpoint_tests checkpoint_test.cpp checkpoint_file_test.cpp)
target_link_libraries(experiment_checkpoint_tests PRIVATE winnow::experiment winnow::checkpoint winnow::archive hdf5::hdf5_cpp hdf5::hdf5 GTest::gtest_main)
winnow_target_defaults(experiment_checkpoint_tests)
gtest_discover_tests(experiment_checkpoint_tests PROPERTIES LABELS "unit" ENVIRONMENT "OMP_WAIT_POLICY=passive" DISCOVERY_TIMEOUT 60)
