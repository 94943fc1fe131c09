# End-to-end tests are added here.
btf_add_tests(render_cli_tests render_cli_test.cpp LIBS btf_core)
add_dependencies(render_cli_tests btf)
add_test(NAME rig_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/rig_cli_test.sh $<TARGET_FILE:btf>)
set_tests_properties(rig_cli PROPERTIES TIMEOUT 120)
btf_add_tests(fit_e2e_tests fit_end_to_end_test.cpp LIBS btf_fitting btf_simulator btf_rig)
if(TARGET fit_e2e_tests)
  add_dependencies(fit_e2e_tests btf)
endif()
