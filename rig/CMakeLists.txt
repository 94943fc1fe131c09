add_library(btf_rig
  motion.cpp
  kinematics.cpp
  plan_plot.cpp
  planner.cpp
  rig_model.cpp
  schedule.cpp
  transport.cpp
  grbl_codes.cpp
  grbl_protocol.cpp
  grbl_streamer.cpp
  grbl_fault.cpp
  grbl_sim_gcode.cpp
  grbl_sim_machine.cpp
  grbl_sim_endpoints.cpp
  grbl_sim_interpreter.cpp
  grbl_simulator.cpp
  grbl_controller.cpp
  rig_driver.cpp
  rig_operations.cpp)
target_link_libraries(btf_rig PUBLIC btf_core PkgConfig::btfkit_serialport)

btf_add_tests(rig_tests
  kinematics_test.cpp
  motion_test.cpp
  plan_plot_test.cpp
  planner_test.cpp
  rig_model_test.cpp
  schedule_test.cpp
  transport_test.cpp
  grbl_codes_test.cpp
  grbl_protocol_test.cpp
  grbl_controller_test.cpp
  rig_driver_test.cpp
  grbl_simulator_test.cpp
  LIBS btf_rig)
