# SPDX-License-Identifier: MIT
# The engine layer: pure computation, Eigen (and OpenMP) only.
add_library(winnow_engine
  src/box.cpp
  src/config.cpp
  src/contact_law.cpp
  src/contact_pass.cpp
  src/integrator.cpp
  src/neighbour_grid.cpp
  src/obstacles.cpp
  src/pair_lists.cpp
  src/simulation.cpp
  src/sphere_store.cpp
  src/state.cpp
  src/straw.cpp
  src/straw_store.cpp
)
add_library(winnow::engine ALIAS winnow_engine)
target_include_directories(winnow_engine PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(winnow_engine PUBLIC Eigen3::Eigen PRIVATE OpenMP::OpenMP_CXX)
winnow_target_defaults(winnow_engine)

# STYLE §2: the engine is pure computation. Fail the configure step if any engine source or
# header includes logging, HDF5, DDS or stream I/O (a ctest in tests/engine checks the same).
file(GLOB_RECURSE _winnow_engine_files CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/include/*.hpp ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/src/*.hpp)
foreach(_file IN LISTS _winnow_engine_files)
  file(STRINGS ${_file} _bad REGEX "^[ \t]*#[ \t]*include[ \t]*[<\"](spdlog|hdf5|H5Cpp|H5[A-Za-z]*\\.h|dds/|cyclonedds|iostream|fstream)")
  if(_bad)
    message(FATAL_ERROR "engine must stay pure computation: ${_file} includes ${_bad}")
  endif()
endforeach()

