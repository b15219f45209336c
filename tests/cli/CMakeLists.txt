# Command-line contract: exit statuses and messages, run as the user would.
add_test(NAME cli_contract COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_contract.sh $<TARGET_FILE:vnmpc>
  ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_contract PROPERTIES LABELS cli TIMEOUT 1500 COST 250)
if(VNMPC_SANITIZE)
  # The sanitizer build is about 5x slower: the demo runs with its smoke-test budgets there.
  set_tests_properties(cli_contract PROPERTIES ENVIRONMENT VNMPC_CONTRACT_QUICK=1)
endif()
