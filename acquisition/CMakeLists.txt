add_library(btf_acquisition
  checksum.cpp
  dataset.cpp
  journal.cpp)
target_link_libraries(btf_acquisition PUBLIC btf_core)

btf_add_tests(acquisition_tests
  test_support.cpp
  dataset_test.cpp
  journal_test.cpp
  LIBS btf_acquisition)
