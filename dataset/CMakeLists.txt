# The dataset format: manifest, journal, checksums, verification, npy export. Depends on core
# only, so that readers of datasets (fitting/) do not link the capture stack.
add_library(btf_dataset
  checksum.cpp
  dataset.cpp
  dataset_inspect.cpp
  image_check.cpp
  journal.cpp
  manifest_rebuild.cpp
  npy_export.cpp)
target_link_libraries(btf_dataset PUBLIC btf_core)

if(BTF_BUILD_TESTS)
  # Temporary folders and small samplings for the tests of dataset/ and acquisition/.
  add_library(btf_test_support STATIC test_support.cpp)
  target_link_libraries(btf_test_support PUBLIC btf_dataset)
endif()

btf_add_tests(dataset_tests
  dataset_inspect_test.cpp
  dataset_test.cpp
  journal_test.cpp
  manifest_rebuild_test.cpp
  npy_export_test.cpp
  LIBS btf_dataset btf_test_support)
