add_library(btf_fitting
  block_kernels.cpp
  data_tensor.cpp
  tucker.cpp)
target_link_libraries(btf_fitting PUBLIC btf_core Eigen3::Eigen TBB::tbb)

btf_add_tests(fitting_tests block_kernels_test.cpp tucker_test.cpp LIBS btf_fitting)
