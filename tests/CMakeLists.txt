# End-to-end tests are added here.
add_test(NAME rig_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/rig_cli_test.sh $<TARGET_FILE:btf>)
set_tests_properties(rig_cli PROPERTIES TIMEOUT 120)
