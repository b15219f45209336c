# Command-line contract: exit statuses and messages, run as the user would.
add_test(NAME cli_contract COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_contract.sh $<TARGET_FILE:vnmpc>
  ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_contract PROPERTIES LABELS cli TIMEOUT 1500 COST 250)
if(VNMPC_SANITIZE)
  # The sanitizer build is about 5x slower: the demo runs with its smoke-test budgets there.
  set_tests_properties(cli_contract PROPERTIES ENVIRONMENT VNMPC_CONTRACT_QUICK=1)
endif()

# Mutated input files and option values (tests/cli/fuzz_inputs.py): every run ends with status
# 0, 1 or 2, no crash or library message, one line and no output for bad input. A fixed seed, so
# a failure replays; fewer cases under the sanitizers (about 3 s a case there against 0.2 s).
find_package(Python3 COMPONENTS Interpreter REQUIRED)
if(VNMPC_SANITIZE)
  set(VNMPC_FUZZ_CASES 20)
else()
  set(VNMPC_FUZZ_CASES 200)
endif()
add_test(NAME cli_fuzz COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_inputs.py
  $<TARGET_FILE:vnmpc> ${PROJECT_SOURCE_DIR} --cases ${VNMPC_FUZZ_CASES})
set_tests_properties(cli_fuzz PROPERTIES LABELS cli TIMEOUT 900 COST 50)
