# The btf program: option parsing and calls into the libraries, one file per subcommand.
add_executable(btf
  main.cpp
  animate_command.cpp
  basis_command.cpp
  capture_command.cpp
  dataset_command.cpp
  eval_command.cpp
  fit_command.cpp
  pipeline_command.cpp
  plan_command.cpp
  render_command.cpp
  rig_command.cpp
  synth_command.cpp)
target_link_libraries(btf PRIVATE btf_pipeline CLI11::CLI11)
set_target_properties(btf PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
