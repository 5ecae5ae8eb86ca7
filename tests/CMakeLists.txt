# SPDX-License-Identifier: MIT
# Tiers (STYLE §9), each its own folder and ctest label:
#   unit        tests/engine, tests/analysis, tests/config: physics and logic, seconds
#   regression  tests/regression: whole scenes and experiments against stored curves
#   service     tests/service: real winnowd and winnow processes over loopback DDS
foreach(tier engine analysis config experiment regression service)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${tier}/CMakeLists.txt)
    add_subdirectory(${tier})
  endif()
endforeach()
