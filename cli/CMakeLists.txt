add_executable(btf
  main.cpp
  plan_command.cpp)
target_link_libraries(btf PRIVATE btf_rig CLI11::CLI11)
set_target_properties(btf PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_sources(btf PRIVATE render_command.cpp)
target_link_libraries(btf PRIVATE btf_simulator)
target_sources(btf PRIVATE dataset_command.cpp)
target_link_libraries(btf PRIVATE btf_acquisition)
target_sources(btf PRIVATE rig_command.cpp)
target_sources(btf PRIVATE fit_command.cpp synth_command.cpp basis_command.cpp eval_command.cpp)
target_link_libraries(btf PRIVATE btf_fitting)
target_sources(btf PRIVATE capture_command.cpp)
target_link_libraries(btf PRIVATE btf_capture)
