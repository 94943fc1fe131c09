# The btf program: option parsing and calls into the libraries, one file per subcommand.
add_library(btf_cli_options STATIC byte_size.cpp option_values.cpp unknown_command.cpp)
target_link_libraries(btf_cli_options PUBLIC btf_fitting CLI11::CLI11)

add_executable(btf
  main.cpp
  animate_command.cpp
  basis_command.cpp
  calibrate_command.cpp
  capture_command.cpp
  dataset_command.cpp
  eval_command.cpp
  fit_command.cpp
  pipeline_command.cpp
  plan_command.cpp
  render_command.cpp
  rig_command.cpp
  rig_link_options.cpp
  synth_command.cpp)
target_link_libraries(btf PRIVATE btf_cli_options btf_pipeline CLI11::CLI11)
if(TARGET btf_mpi)
  target_link_libraries(btf PRIVATE btf_mpi_fit btf_mpi_capture)
endif()
target_compile_definitions(btf PRIVATE BTF_VERSION="${PROJECT_VERSION}")
set_target_properties(btf PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

btf_add_tests(cli_unit_tests option_values_test.cpp unknown_command_test.cpp LIBS btf_cli_options)
