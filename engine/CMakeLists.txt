# SPDX-License-Identifier: MIT
# The engine layer: pure computation, Eigen (and OpenMP) only.
add_library(winnow_engine
  src/config.cpp
  src/simulation.cpp
)
add_library(winnow::engine ALIAS winnow_engine)
target_include_directories(winnow_engine PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(winnow_engine PUBLIC Eigen3::Eigen PRIVATE OpenMP::OpenMP_CXX)
winnow_target_defaults(winnow_engine)

add_subdirectory(analysis)
add_subdirectory(experiment)
