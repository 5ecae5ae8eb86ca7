# SPDX-License-Identifier: MIT
# The service tier (label "service"): real winnowd and winnow processes over loopback DDS. Each
# test has its own domain id (101…), so `ctest -j2` is safe.
add_executable(service_probe service_probe.cpp bus_fuzz.cpp security_probe.cpp)
target_link_libraries(service_probe PRIVATE winnow::idl winnow::config hdf5::hdf5)
winnow_target_defaults(service_probe)

# The election rules alone (no DDS, no processes).
add_executable(claim_book_test claim_book_test.cpp)
target_link_libraries(claim_book_test PRIVATE winnow::server)
winnow_target_defaults(claim_book_test)
add_test(NAME service_claim_book COMMAND claim_book_test)
set_tests_properties(service_claim_book PROPERTIES LABELS "service" TIMEOUT 30)

# The job states and their stored names (no DDS).
add_executable(job_state_test job_state_test.cpp)
target_link_libraries(job_state_test PRIVATE winnow::server GTest::gtest_main)
winnow_target_defaults(job_state_test)
add_test(NAME service_job_state COMMAND job_state_test)
set_tests_properties(service_job_state PROPERTIES LABELS "service" TIMEOUT 30)

# The fault-injection shim (LD_PRELOAD): full or failing disks for the fault tests (issue 10,
# defects 4, 5 and 8), without mount privileges. See fault_shim.c.
add_library(winnow_fault_shim SHARED fault_shim.c)
target_link_libraries(winnow_fault_shim PRIVATE ${CMAKE_DL_LIBS})

# How much slower than the release build these processes run: the tests' waits for an answer
# (common.sh's wait_state, wait_log and client --timeout, service_probe's deadlines) and their
# ctest timeouts are multiplied by it. ThreadSanitizer makes the servers and clients 5–15× slower
# (tiny jobs, DDS discovery, a burst of 10 MB strings): the tsan preset's build uses 8. The server's
# The servers' election window (claim_settle_s) and the short 2 s lease of the work-sharing tests
# are scaled too (common.sh): with 0.3 s a slower server's bid arrives after the election and a
# job starts on both (handed over: the protocol's answer to a late bid, but not what the tests
# ask). drain_timeout_s and the tests' own settings stay: those are what is tested.
# WINNOW_TEST_MEMORY_SCALE is the factor on the tests' memory bounds (TSan's shadow memory, 5×).
if(WINNOW_SANITIZE_THREAD)
  set(WINNOW_TEST_TIME_SCALE 8 CACHE STRING "service tests: factor on their waits and timeouts")
  set(WINNOW_TEST_MEMORY_SCALE 5 CACHE STRING "service tests: factor on their memory bounds")
else()
  set(WINNOW_TEST_TIME_SCALE 1 CACHE STRING "service tests: factor on their waits and timeouts")
  set(WINNOW_TEST_MEMORY_SCALE 1 CACHE STRING "service tests: factor on their memory bounds")
endif()
math(EXPR _timeout "300 * ${WINNOW_TEST_TIME_SCALE}")
math(EXPR _soak_timeout "900 * ${WINNOW_TEST_TIME_SCALE}")
math(EXPR _ledger_timeout "120 * ${WINNOW_TEST_TIME_SCALE}")

set(_service_tests
  roundtrip:101
  cancel:102
  isolation:103
  kill_restart:105
  client_killed:106
  bad_input:107
  eval:108
  sigterm:109
  load:110
  sweep:111
  crop_set:112
  share_work:120
  takeover:121
  late_joiner:122
  stall:123
  eval_stream:124
  calibrate:125
  calibrate_optuna:126
  bad_utf8:130
  job_id_length:131
  max_attempts:132
  drain:134
  cancel_early:135
  drain_cpu:136
  presets:137
  cli:138
  claims_bounded:150
  duplicate_id:151
  late_retention:152
  soak:153
  soak_two:154
  fault_archive:140
  fault_journal:141
  fault_journal_eio:145
  corrupt_journal:142
  garbage_archive:143
  shared_archive_dir:144
  bus_fuzz:160
  split_verdict:161
  lossy_election:162
  checkpoint_kill:180
  checkpoint_takeover:181
  work_stealing:190
  drain_handoff:191
)
# winnow_service_test(NAME DOMAIN SCRIPT [VAR=VALUE...]): ctest service_NAME runs
# test_SCRIPT.sh on its own domain id and work folder, with the binaries, the scales and the
# loopback configuration in its environment, and the extra variables given.
function(winnow_service_test name domain script)
  add_test(NAME service_${name} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_${script}.sh)
  set(env ${ARGN}
    "WINNOW_TEST_TIME_SCALE=${WINNOW_TEST_TIME_SCALE}" "WINNOW_TEST_MEMORY_SCALE=${WINNOW_TEST_MEMORY_SCALE}"
    "WINNOWD=$<TARGET_FILE:winnowd>" "WINNOW=$<TARGET_FILE:winnow_cli>" "WINNOW_RUN=$<TARGET_FILE:winnow-run>"
    "PROBE=$<TARGET_FILE:service_probe>" "FAULT_SHIM=$<TARGET_FILE:winnow_fault_shim>"
    "WINNOW_TEST_DOMAIN=${domain}" "WINNOW_TEST_DIR=${CMAKE_CURRENT_BINARY_DIR}/work_${name}"
    "WINNOW_SOURCE_DIR=${PROJECT_SOURCE_DIR}" "CYCLONEDDS_URI=file://${PROJECT_SOURCE_DIR}/deploy/cyclonedds-loopback.xml")
  set_tests_properties(service_${name} PROPERTIES LABELS "service" TIMEOUT ${_timeout} ENVIRONMENT "${env}")
endfunction()

foreach(entry ${_service_tests})
  string(REPLACE ":" ";" parts ${entry})
  list(GET parts 0 name)
  list(GET parts 1 domain)
  winnow_service_test(${name} ${domain} ${name})
endforeach()

# DDS Security (README "Security"): the same scripts' helpers with WINNOW_TEST_SECURITY=1, which
# makes a test PKI in the work folder (deploy/security/make-identities.sh) and starts every server
# and client with an identity. name:domain:script; security_takeover is test_takeover.sh secured.
foreach(entry security_unauthenticated:185:security_unauthenticated security_forge:186:security_forge
              security_cancel:187:security_cancel security_takeover:188:takeover)
  string(REPLACE ":" ";" parts ${entry})
  list(GET parts 0 name)
  list(GET parts 1 domain)
  list(GET parts 2 script)
  winnow_service_test(${name} ${domain} ${script} WINNOW_TEST_SECURITY=1)
endforeach()

# The stall test with Cyclone's default participant lease (10 s) instead of short_lease's 2 s: the
# lease outlives the claims' liveliness (msg::server_lease, 3 s), so the stalled owner's claims
# lapse while its participant stays, and nothing of its own comes again when it resumes.
winnow_service_test(stall_default_lease 192 stall STALL_LEASE=default)

# The soak tests' nightly mode (WINNOW_SOAK_KILLS=100, README "Soak test") runs for minutes.
set_tests_properties(service_soak service_soak_two PROPERTIES TIMEOUT ${_soak_timeout})

# The job ledger and the workers, white-box, over a real journal and loopback DDS (issue 10,
# defect 6: the cancel race). Its own domain id.
add_executable(job_ledger_test job_ledger_test.cpp)
target_include_directories(job_ledger_test PRIVATE ${PROJECT_SOURCE_DIR}/server/src)
target_link_libraries(job_ledger_test PRIVATE winnow::server winnow::idl winnow::archive winnow::config spdlog::spdlog
                      GTest::gtest_main)
target_compile_definitions(job_ledger_test PRIVATE WINNOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
winnow_target_defaults(job_ledger_test)
add_test(NAME service_job_ledger COMMAND job_ledger_test)
set_tests_properties(service_job_ledger PROPERTIES LABELS "service" TIMEOUT ${_ledger_timeout}
  ENVIRONMENT "WINNOW_TEST_DOMAIN=133;CYCLONEDDS_URI=file://${PROJECT_SOURCE_DIR}/deploy/cyclonedds-loopback.xml")
