add_executable(btf
  main.cpp
  plan_command.cpp)
target_link_libraries(btf PRIVATE btf_rig CLI11::CLI11)
set_target_properties(btf PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
