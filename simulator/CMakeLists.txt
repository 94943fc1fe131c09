# OpenCV (Debian's libopencv-dev + libopencv-contrib-dev): the aruco dictionary prints the
# sample plate's markers and the ChArUco calibration board; imgproc blurs a defocused lens.
find_package(OpenCV REQUIRED COMPONENTS core imgproc calib3d aruco)

add_library(btf_simulator
  camera_model.cpp
  capture_set.cpp
  heightfield.cpp
  perspective_camera.cpp
  procedural.cpp
  reflectance.cpp
  sample_plate.cpp
  renderer.cpp
  scene.cpp
  shape_scene.cpp
  sensor.cpp
  sensor_rays.cpp
  surface.cpp
  surface_spec.cpp)
target_link_libraries(btf_simulator PUBLIC btf_core embree TBB::tbb Eigen3::Eigen
  PRIVATE opencv_core opencv_imgproc opencv_aruco)

btf_add_tests(simulator_tests perspective_camera_test.cpp renderer_test.cpp scene_test.cpp shape_scene_test.cpp sensor_rays_test.cpp sensor_test.cpp surface_test.cpp LIBS btf_simulator)
