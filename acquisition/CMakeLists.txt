add_library(btf_acquisition
  bonn_import.cpp
  capture_runner.cpp
  command_camera.cpp
  grbl_capture_rig.cpp
  sample_writer.cpp)
target_link_libraries(btf_acquisition PUBLIC btf_dataset btf_rig TBB::tbb)

# The `btf capture` workflow and the simulator as a camera: kept apart so that readers of
# datasets (fitting/) do not link Embree.
find_package(OpenCV REQUIRED COMPONENTS core imgproc calib3d aruco photo)
add_library(btf_capture
  calibration.cpp
  camera_response.cpp
  camera_placement.cpp
  capture_job.cpp
  capture_session.cpp
  hdr_merge.cpp
  perspective_camera.cpp
  perspective_capture.cpp
  plate_alignment.cpp
  radiometry.cpp
  rectification.cpp
  simulated_camera.cpp)
target_link_libraries(btf_capture PUBLIC btf_acquisition btf_simulator
  PRIVATE opencv_core opencv_imgproc opencv_calib3d opencv_aruco opencv_photo)

# The render-only capture shared across MPI ranks (acquisition/mpi_render.h), with MPI.
if(TARGET btf_mpi)
  add_library(btf_mpi_capture STATIC mpi_render.cpp)
  target_link_libraries(btf_mpi_capture PUBLIC btf_capture btf_mpi)
endif()

btf_add_tests(acquisition_tests
  bonn_import_test.cpp
  calibration_test.cpp
  camera_response_test.cpp
  capture_e2e_test.cpp
  capture_faults_e2e_test.cpp
  capture_runner_test.cpp
  command_camera_test.cpp
  grbl_capture_test.cpp
  perspective_camera_test.cpp
  plate_alignment_test.cpp
  rectification_test.cpp
  LIBS btf_capture btf_test_support)
if(TARGET acquisition_tests)
  add_dependencies(acquisition_tests btf)  # the end-to-end tests run the btf program
endif()
