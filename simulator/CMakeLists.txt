add_library(btf_simulator
  capture_set.cpp
  heightfield.cpp
  procedural.cpp
  reflectance.cpp
  renderer.cpp
  scene.cpp
  shape_scene.cpp
  sensor.cpp
  surface.cpp
  surface_spec.cpp)
target_link_libraries(btf_simulator PUBLIC btf_core embree TBB::tbb Eigen3::Eigen)

btf_add_tests(simulator_tests renderer_test.cpp scene_test.cpp shape_scene_test.cpp sensor_test.cpp surface_test.cpp LIBS btf_simulator)
