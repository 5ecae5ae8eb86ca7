# SPDX-License-Identifier: MIT
# Warnings, sanitizers and tuning in one place: every winnow target calls winnow_target_defaults().
add_library(winnow_defaults INTERFACE)
add_library(winnow::defaults ALIAS winnow_defaults)
target_compile_options(winnow_defaults INTERFACE
  $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion
    -Wnon-virtual-dtor -Wold-style-cast -Woverloaded-virtual -Wnull-dereference>)
if(WINNOW_SANITIZE)
  target_compile_options(winnow_defaults INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer)
  target_link_options(winnow_defaults INTERFACE -fsanitize=address,undefined)
endif()
if(WINNOW_NATIVE)
  target_compile_options(winnow_defaults INTERFACE -march=native)
endif()

function(winnow_target_defaults target)
  target_link_libraries(${target} PRIVATE winnow::defaults)
endfunction()
