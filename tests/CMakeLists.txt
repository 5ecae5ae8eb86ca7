# SPDX-License-Identifier: MIT
# Tiers (STYLE §9), each its own folder and ctest label:
#   unit        tests/engine, tests/experiment, tests/analysis, tests/config, tests/runner, tests/idl,
#               tests/server, tests/client: physics and logic, seconds
#   regression  tests/regression: whole scenes and experiments against stored curves
#   service     tests/service: real winnowd and winnow processes over loopback DDS
set(service_tiers idl server client service)
foreach(tier engine experiment analysis config runner idl server client regression service)
  if(NOT WINNOW_BUILD_SERVICE AND tier IN_LIST service_tiers)
    continue()
  endif()
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${tier}/CMakeLists.txt)
    add_subdirectory(${tier})
  endif()
endforeach()

# `--version` on every program prints "<program> <the project's version>" (CMakeLists.txt) and exits 0.
set(_versioned winnow-run)
if(WINNOW_BUILD_SERVICE)
  list(APPEND _versioned winnowd winnow_cli)
endif()
foreach(target ${_versioned})
  get_target_property(_name ${target} OUTPUT_NAME)
  if(NOT _name)
    set(_name ${target})
  endif()
  # Exit status 0 and exactly that line, nothing else.
  add_test(NAME version.${_name}
           COMMAND sh -c "out=$($0 --version) && test \"$out\" = \"$1\"" $<TARGET_FILE:${target}> "${_name} ${PROJECT_VERSION}")
  set_tests_properties(version.${_name} PROPERTIES LABELS "unit")
  # One exit-code table for all three (README "Exit codes"): an unknown option is a usage error, 2.
  add_test(NAME exit_code.bad_argument.${_name}
           COMMAND sh -c "$0 --no-such-option >/dev/null 2>&1; test $? -eq 2" $<TARGET_FILE:${target}>)
  set_tests_properties(exit_code.bad_argument.${_name} PROPERTIES LABELS "unit")
endforeach()

# The Debian package (label "package"): cpack on this build tree, unpacked and run from a scratch root.
if(WINNOW_BUILD_SERVICE)
  add_test(NAME package.deb COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/package/test_deb.sh)
  set_tests_properties(package.deb PROPERTIES LABELS "package" TIMEOUT 300
    ENVIRONMENT "BUILD_DIR=${PROJECT_BINARY_DIR};SOURCE_DIR=${PROJECT_SOURCE_DIR};WORK=${CMAKE_CURRENT_BINARY_DIR}/work_package")
endif()
