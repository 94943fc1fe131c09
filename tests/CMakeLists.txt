# End-to-end tests are added here.
btf_add_tests(render_cli_tests render_cli_test.cpp LIBS btf_core)
add_dependencies(render_cli_tests btf)
add_test(NAME rig_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/rig_cli_test.sh $<TARGET_FILE:btf>)
set_tests_properties(rig_cli PROPERTIES TIMEOUT 120)
