# End-to-end tests are added here.
btf_add_tests(render_cli_tests render_cli_test.cpp LIBS btf_core btf_rig)
add_dependencies(render_cli_tests btf)
add_test(NAME rig_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/rig_cli_test.sh $<TARGET_FILE:btf>)
math(EXPR btf_script_timeout "120 * ${BTF_TEST_TIMEOUT_SCALE}")
set_tests_properties(rig_cli PROPERTIES TIMEOUT ${btf_script_timeout}
                     ENVIRONMENT "TMPDIR=${BTF_TEST_TMPDIR}")
btf_add_tests(fit_e2e_tests fit_end_to_end_test.cpp LIBS btf_fitting btf_simulator btf_rig)
if(TARGET fit_e2e_tests)
  add_dependencies(fit_e2e_tests btf)
endif()
btf_add_tests(cli_tests cli_plan_test.cpp cli_test.cpp rig_link_test.cpp fit_checksum_test.cpp LIBS btf_rig)
if(TARGET cli_tests)
  add_dependencies(cli_tests btf)
endif()
# The installed package, used from a project outside this tree (cmake/consumer_test.cmake).
add_test(NAME consumer_package
         COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                 -DGENERATOR=${CMAKE_GENERATOR} -DCXX=${CMAKE_CXX_COMPILER}
                 -P ${PROJECT_SOURCE_DIR}/cmake/consumer_test.cmake)
set_tests_properties(consumer_package PROPERTIES TIMEOUT 300)
btf_add_tests(scale_tests scale_test.cpp LIBS btf_fitting btf_simulator btf_rig btf_test_support)
if(TARGET scale_tests)
  add_dependencies(scale_tests btf)
  # The 2-rank fit and capture run where btf was built with MPI (core/CMakeLists.txt) and
  # mpirun exists.
  find_program(BTF_MPIEXEC NAMES mpirun mpiexec)
  if(TARGET btf_mpi AND BTF_MPIEXEC)
    target_compile_definitions(scale_tests PRIVATE BTF_MPIEXEC="${BTF_MPIEXEC}")
  endif()
endif()
# Hostile and broken input through the real program: one ctest per case (issues 18 and 19).
foreach(case rig_limits_1e300 rig_accel_1e-300 rig_limits_1e5 rig_range_three_turns
             rig_settle_1e300 yaml_value_is_a_list yaml_value_is_a_mapping yaml_key_is_a_list
             yaml_key_is_a_mapping yaml_duplicate_key yaml_duplicate_nested_key
             sampling_count_1e9 sampling_too_many_pairs_to_plan dataset_image_size_huge
             heightmap_header_60000 view_1e308 fault_line_1e300 camera_attempts_0
             import_unreadable_image journal_angle_95 journal_angle_1e300
             journal_light_theta_nan journal_two_pairs_one_file manifest_two_pairs_one_file
             manifest_angle_1e300 stale_temporaries pipeline_killed_in_heldout)
  add_test(NAME bad_input:${case}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bad_input_test.sh $<TARGET_FILE:btf> ${case})
  set_tests_properties(bad_input:${case} PROPERTIES TIMEOUT ${btf_script_timeout}
                       ENVIRONMENT "TMPDIR=${BTF_TEST_TMPDIR}")
endforeach()
btf_add_tests(novel_direction_tests novel_directions_test.cpp LIBS btf_fitting btf_simulator btf_rig)
