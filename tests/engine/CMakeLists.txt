# SPDX-License-Identifier: MIT
# Unit physics of the engine (STYLE §9, label "unit"): contacts, integrator, search, straw, box.
set(_winnow_engine_tests
  contact_test
  friction_test
  energy_test
  neighbour_test
  straw_test
  straw_spin_test
  grating_test
  straw_support_test
  straw_joint_test
  determinism_test
  config_test
  damping_test
  rolling_test
  bending_test_test
  bulk_density_test_test
  repose_test_test
  straw_pass_test
  stability_test
  restitution_test
)
foreach(_t IN LISTS _winnow_engine_tests)
  add_executable(engine_${_t} ${_t}.cpp)
  target_link_libraries(engine_${_t} PRIVATE winnow::engine winnow::experiment GTest::gtest_main)
  winnow_target_defaults(engine_${_t})
  if(_t STREQUAL "determinism_test")
    continue()  # below: one of its tests runs OpenMP on two threads
  endif()
  gtest_discover_tests(engine_${_t} PROPERTIES LABELS "unit" DISCOVERY_TIMEOUT 60)
endforeach()

# The tests that run an OpenMP region on two threads carry the label "openmp_threads" too; the
# tsan test preset leaves them out (CMakePresets.json). libgomp is not instrumented, so
# ThreadSanitizer does not see its barriers: every per-pair slot that one thread writes before an
# `omp for`'s barrier and another reads after it is reported as a race that cannot happen (the
# first report was contact_pass.cpp's segment_pair → hand_over_segment_pairs, across the barrier
# of `omp for` and `omp single`). The engine's num_threads clauses override OMP_NUM_THREADS, so
# the preset's OMP_NUM_THREADS=1 does not make them one thread.
gtest_discover_tests(engine_determinism_test TEST_FILTER "-Determinism.OneAndTwoThreadsGiveTheSameBits"
                     PROPERTIES LABELS "unit" DISCOVERY_TIMEOUT 60)
# Added by hand: gtest_discover_tests (CMake 3.25) splits a list of labels into separate arguments.
add_test(NAME Determinism.OneAndTwoThreadsGiveTheSameBits
         COMMAND engine_determinism_test --gtest_filter=Determinism.OneAndTwoThreadsGiveTheSameBits)
set_tests_properties(Determinism.OneAndTwoThreadsGiveTheSameBits PROPERTIES LABELS "unit;openmp_threads")

# The engine is pure computation: no logging, HDF5, DDS or stream I/O includes (STYLE §2).
add_test(NAME engine_purity
  COMMAND ${CMAKE_COMMAND} "-DPURE_DIRS=${PROJECT_SOURCE_DIR}/engine;${PROJECT_SOURCE_DIR}/experiment;${PROJECT_SOURCE_DIR}/analysis" -P ${CMAKE_CURRENT_SOURCE_DIR}/check_engine_purity.cmake)
set_tests_properties(engine_purity PROPERTIES LABELS "unit")
