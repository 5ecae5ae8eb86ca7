# SPDX-License-Identifier: MIT
# Unit physics of the engine (STYLE §9, label "unit"): contacts, integrator, search, straw, box.
set(_winnow_engine_tests
  contact_test
  friction_test
  energy_test
  neighbour_test
  straw_test
  straw_spin_test
  straw_stack_test
  grating_test
  straw_support_test
  straw_joint_test
  determinism_test
  checkpoint_test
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
  # Tests step scenes on 2 and 3 threads (determinism, neighbour): on a CI machine with fewer
  # free cores than that, spinning OpenMP threads would take 10x longer (bench/RESULTS.md).
  gtest_discover_tests(engine_${_t} PROPERTIES LABELS "unit" ENVIRONMENT "OMP_WAIT_POLICY=passive" DISCOVERY_TIMEOUT 60)
endforeach()
# The step's barrier is internal to the engine (engine/src), header-only.
add_executable(engine_team_barrier_test team_barrier_test.cpp)
target_include_directories(engine_team_barrier_test PRIVATE ${PROJECT_SOURCE_DIR}/engine/src)
target_link_libraries(engine_team_barrier_test PRIVATE GTest::gtest_main)
winnow_target_defaults(engine_team_barrier_test)
gtest_discover_tests(engine_team_barrier_test PROPERTIES LABELS "unit" DISCOVERY_TIMEOUT 60 TIMEOUT 60)

# The neighbour lists' rebuild trigger is internal to the engine (engine/src/skin_trigger.hpp).
add_executable(engine_skin_trigger_test skin_trigger_test.cpp)
target_include_directories(engine_skin_trigger_test PRIVATE ${PROJECT_SOURCE_DIR}/engine/src)
target_link_libraries(engine_skin_trigger_test PRIVATE winnow::engine GTest::gtest_main)
winnow_target_defaults(engine_skin_trigger_test)
gtest_discover_tests(engine_skin_trigger_test PROPERTIES LABELS "unit" ENVIRONMENT "OMP_WAIT_POLICY=passive" DISCOVERY_TIMEOUT 60)

# The engine is pure computation: no logging, HDF5, DDS or stream I/O includes (STYLE §2).
add_test(NAME engine_purity
  COMMAND ${CMAKE_COMMAND} "-DPURE_DIRS=${PROJECT_SOURCE_DIR}/engine;${PROJECT_SOURCE_DIR}/experiment;${PROJECT_SOURCE_DIR}/analysis" -P ${CMAKE_CURRENT_SOURCE_DIR}/check_engine_purity.cmake)
set_tests_properties(engine_purity PROPERTIES LABELS "unit")
