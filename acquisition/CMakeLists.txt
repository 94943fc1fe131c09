add_library(btf_acquisition
  bonn_import.cpp
  capture_runner.cpp
  checksum.cpp
  command_camera.cpp
  dataset.cpp
  dataset_inspect.cpp
  journal.cpp
  npy_export.cpp
  srgb.cpp)
target_link_libraries(btf_acquisition PUBLIC btf_core btf_rig TBB::tbb)

btf_add_tests(acquisition_tests
  test_support.cpp
  bonn_import_test.cpp
  capture_runner_test.cpp
  command_camera_test.cpp
  dataset_inspect_test.cpp
  dataset_test.cpp
  journal_test.cpp
  npy_export_test.cpp
  LIBS btf_acquisition)
