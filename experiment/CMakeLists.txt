# SPDX-License-Identifier: MIT
# The separation experiment and the virtual calibration tests (straw bending, bulk density, angle of repose), on top of the engine. Pure computation.
add_library(winnow_experiment
  src/experiment.cpp
  src/scene.cpp
  src/validation.cpp
  src/bending_test.cpp
  src/bulk_density_test.cpp
  src/straw_pass.cpp
  src/repose_test.cpp
  src/run_state.cpp
)
add_library(winnow::experiment ALIAS winnow_experiment)
target_include_directories(winnow_experiment PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(winnow_experiment PUBLIC winnow::engine)
winnow_target_defaults(winnow_experiment)
