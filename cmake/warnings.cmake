# SPDX-License-Identifier: MIT
# Warnings, sanitizers and tuning in one place: every winnow target calls winnow_target_defaults().
add_library(winnow_defaults INTERFACE)
add_library(winnow::defaults ALIAS winnow_defaults)
target_compile_options(winnow_defaults INTERFACE
  $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion
    -Wnon-virtual-dtor -Wold-style-cast -Woverloaded-virtual -Wnull-dereference>)
if(WINNOW_SANITIZE AND WINNOW_SANITIZE_THREAD)
  message(FATAL_ERROR "WINNOW_SANITIZE (ASan) and WINNOW_SANITIZE_THREAD (TSan) cannot be combined")
endif()
if(WINNOW_SANITIZE)
  # GCC's -fsanitize=undefined leaves out float-cast-overflow (a double out of an integer's range
  # cast to it), the undefined behaviour a decoder of untrusted numbers is most likely to have; and
  # UBSan only prints and goes on unless told not to recover, so a test would pass over it.
  set(_winnow_sanitizers -fsanitize=address,undefined,float-cast-overflow
                         -fno-sanitize-recover=undefined,float-cast-overflow)
  target_compile_options(winnow_defaults INTERFACE ${_winnow_sanitizers} -fno-omit-frame-pointer)
  target_link_options(winnow_defaults INTERFACE ${_winnow_sanitizers})
endif()
if(WINNOW_SANITIZE_THREAD)
  # Cyclone DDS, HDF5, SQLite and libgomp are not instrumented: tests/tsan.supp says what is
  # suppressed in them and why, and the tsan test preset runs OpenMP on one thread.
  target_compile_options(winnow_defaults INTERFACE -fsanitize=thread -fno-omit-frame-pointer)
  target_link_options(winnow_defaults INTERFACE -fsanitize=thread)
endif()
if(WINNOW_NATIVE)
  target_compile_options(winnow_defaults INTERFACE -march=native)
endif()

function(winnow_target_defaults target)
  target_link_libraries(${target} PRIVATE winnow::defaults)
endfunction()
