# End-to-end tests are added here.
btf_add_tests(fit_e2e_tests fit_end_to_end_test.cpp LIBS btf_fitting btf_simulator btf_rig)
if(TARGET fit_e2e_tests)
  add_dependencies(fit_e2e_tests btf)
endif()
