# SPDX-License-Identifier: MIT
# Fails if any file of the engine layer (engine/, analysis and experiment included) includes
# spdlog, HDF5, DDS, <iostream> or <fstream>.
file(GLOB_RECURSE files ${ENGINE_DIR}/*.hpp ${ENGINE_DIR}/*.cpp ${ENGINE_DIR}/*.h)
set(bad "")
foreach(f IN LISTS files)
  file(STRINGS ${f} hits REGEX "^[ \t]*#[ \t]*include[ \t]*[<\"](spdlog|hdf5|H5Cpp|H5[A-Za-z]*\\.h|dds/|cyclonedds|iostream|fstream)")
  if(hits)
    list(APPEND bad "${f}: ${hits}")
  endif()
endforeach()
if(bad)
  message(FATAL_ERROR "engine files include forbidden headers:\n${bad}")
endif()
list(LENGTH files n)
message(STATUS "engine purity: ${n} files clean")
