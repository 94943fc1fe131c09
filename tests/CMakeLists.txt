# End-to-end tests are added here.
btf_add_tests(cli_tests cli_plan_test.cpp LIBS btf_rig)
if(TARGET cli_tests)
  add_dependencies(cli_tests btf)
endif()
