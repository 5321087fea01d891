# The scenario parser under libFuzzer (docs/robustness.md). fuzz_scenario.cpp is the target.
#  - every build with the sanitizer test set (VSERVO_TESTS all or sanitizers): fuzz_scenario_replay feeds it the regression inputs (crashes the fuzzer found,
#    regressions/), the bad-scenario corpus and one shipped scenario per kind (the seeds; every
#    shipped scenario is loaded by other tests): CTest fuzz_regressions.
#  - VSERVO_FUZZ=ON (clang, sanitizers): fuzz_scenario, the libFuzzer binary (scripts/fuzz.sh).
add_executable(fuzz_scenario_replay fuzz_scenario.cpp replay_main.cpp)
target_link_libraries(fuzz_scenario_replay PRIVATE vservo::vservo)
add_test(NAME fuzz_regressions
  COMMAND fuzz_scenario_replay ${CMAKE_CURRENT_SOURCE_DIR}/regressions ${PROJECT_SOURCE_DIR}/tests/data/bad_scenarios
          ${PROJECT_SOURCE_DIR}/scenarios/ibvs_4pts.yaml ${PROJECT_SOURCE_DIR}/scenarios/i4r_paper.yaml
          ${PROJECT_SOURCE_DIR}/scenarios/arm_ibvs_test1.yaml ${PROJECT_SOURCE_DIR}/scenarios/planning_test1_images.yaml)
set_tests_properties(fuzz_regressions PROPERTIES LABELS unit TIMEOUT 300)

if(VSERVO_FUZZ)
  add_executable(fuzz_scenario fuzz_scenario.cpp)
  target_link_libraries(fuzz_scenario PRIVATE vservo::vservo)
  target_link_options(fuzz_scenario PRIVATE -fsanitize=fuzzer)
endif()

# The tracking-file parser (vservo track) the same way: fuzz_tracking_replay replays the bad
# tracking corpus and the example tracking files (CTest fuzz_tracking_regressions);
# VSERVO_FUZZ=ON builds the libFuzzer binary fuzz_tracking (scripts/fuzz.sh, VSERVO_FUZZ_TARGET=tracking).
add_executable(fuzz_tracking_replay fuzz_tracking.cpp replay_main.cpp)
target_link_libraries(fuzz_tracking_replay PRIVATE vservo::vservo)
add_test(NAME fuzz_tracking_regressions
  COMMAND fuzz_tracking_replay ${PROJECT_SOURCE_DIR}/tests/data/bad_tracking ${PROJECT_SOURCE_DIR}/examples/tracking)
set_tests_properties(fuzz_tracking_regressions PROPERTIES LABELS unit TIMEOUT 300)
if(VSERVO_FUZZ)
  add_executable(fuzz_tracking fuzz_tracking.cpp)
  target_link_libraries(fuzz_tracking PRIVATE vservo::vservo)
  target_link_options(fuzz_tracking PRIVATE -fsanitize=fuzzer)
endif()
