# End-to-end tests are added here.
btf_add_tests(render_cli_tests render_cli_test.cpp LIBS btf_core btf_rig)
add_dependencies(render_cli_tests btf)
add_test(NAME rig_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/rig_cli_test.sh $<TARGET_FILE:btf>)
set_tests_properties(rig_cli PROPERTIES TIMEOUT 120)
btf_add_tests(fit_e2e_tests fit_end_to_end_test.cpp LIBS btf_fitting btf_simulator btf_rig)
if(TARGET fit_e2e_tests)
  add_dependencies(fit_e2e_tests btf)
endif()
btf_add_tests(cli_tests cli_plan_test.cpp cli_test.cpp LIBS btf_rig)
if(TARGET cli_tests)
  add_dependencies(cli_tests btf)
endif()
# The installed package, used from a project outside this tree (cmake/consumer_test.cmake).
add_test(NAME consumer_package
         COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                 -DGENERATOR=${CMAKE_GENERATOR} -DCXX=${CMAKE_CXX_COMPILER}
                 -P ${PROJECT_SOURCE_DIR}/cmake/consumer_test.cmake)
set_tests_properties(consumer_package PROPERTIES TIMEOUT 300)
btf_add_tests(novel_direction_tests novel_directions_test.cpp LIBS btf_fitting btf_simulator btf_rig)
