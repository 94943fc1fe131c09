add_executable(btf
  main.cpp)
target_link_libraries(btf PRIVATE btf_rig CLI11::CLI11)
set_target_properties(btf PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_sources(btf PRIVATE dataset_command.cpp)
target_link_libraries(btf PRIVATE btf_acquisition)
target_sources(btf PRIVATE fit_command.cpp synth_command.cpp basis_command.cpp eval_command.cpp)
target_link_libraries(btf PRIVATE btf_fitting)
