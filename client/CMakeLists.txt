# SPDX-License-Identifier: MIT
# winnow, the client CLI: the IDL and DDS layer, analysis (fits, designs, regression) and the
# archive reader; nothing of the engine.
add_library(winnow_client STATIC
  src/client_bus.cpp
  src/job_document.cpp
  src/status_board.cpp
  src/job_batch.cpp
  src/text_format.cpp
  src/terminal_plot.cpp
  src/bus_commands.cpp
  src/study_commands.cpp
  src/archive_commands.cpp
  src/job_filter.cpp
  src/completion.cpp
)
target_include_directories(winnow_client PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(winnow_client PUBLIC winnow::idl winnow::analysis winnow::archive CLI11::CLI11 Threads::Threads)
winnow_target_defaults(winnow_client)

add_executable(winnow_cli src/main.cpp)
set_target_properties(winnow_cli PROPERTIES OUTPUT_NAME winnow)
target_link_libraries(winnow_cli PRIVATE winnow_client CLI11::CLI11)
target_compile_definitions(winnow_cli PRIVATE WINNOW_VERSION="${PROJECT_VERSION}")
winnow_target_defaults(winnow_cli)
install(TARGETS winnow_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
