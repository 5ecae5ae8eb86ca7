# SPDX-License-Identifier: MIT
# Analysis: curve fits, designs, regression. Eigen, and nlohmann_json for the fit object (fit_json).
add_library(winnow_analysis
  src/comparison.cpp
  src/curve_fit.cpp
  src/curve_summary.cpp
  src/design.cpp
  src/distributions.cpp
  src/fit_json.cpp
  src/input_error.cpp
  src/regression.cpp
  src/replicates.cpp
)
add_library(winnow::analysis ALIAS winnow_analysis)
target_include_directories(winnow_analysis PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(winnow_analysis PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json)
winnow_target_defaults(winnow_analysis)
