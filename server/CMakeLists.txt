# SPDX-License-Identifier: MIT
# winnowd: a thin main over winnow_server, the library the tests link.
add_library(winnow_server STATIC
  src/server_config.cpp
  src/job_state.cpp
  src/journal.cpp
  src/request_mapping.cpp
  src/job_runner.cpp
  src/claim_book.cpp
  src/bus.cpp
  src/admission.cpp
  src/work_sharing.cpp
  src/job_ledger.cpp
  src/worker_pool.cpp
  src/instance_lock.cpp
  src/server.cpp
  src/server_identity.cpp
  src/server_arrivals.cpp
  src/server_sharing.cpp
  src/server_recovery.cpp
  src/command_line.cpp
)
add_library(winnow::server ALIAS winnow_server)
target_include_directories(winnow_server PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(winnow_server
  PUBLIC winnow::experiment nlohmann_json::nlohmann_json
  PRIVATE winnow::idl winnow::archive winnow::checkpoint winnow::config winnow::analysis spdlog::spdlog SQLite::SQLite3
          CLI11::CLI11 Threads::Threads)
target_compile_definitions(winnow_server PRIVATE WINNOW_VERSION="${PROJECT_VERSION}")
winnow_target_defaults(winnow_server)

add_executable(winnowd src/main.cpp)
target_link_libraries(winnowd PRIVATE winnow::server)
winnow_target_defaults(winnowd)
install(TARGETS winnowd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
