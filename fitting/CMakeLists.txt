add_library(btf_fitting
  basis_sheet.cpp
  block_kernels.cpp
  completion.cpp
  data_tensor.cpp
  dataset_tensor.cpp
  evaluation.cpp
  float_buffer.cpp
  interpolation.cpp
  ring_interpolation.cpp
  synthesis.cpp
  tensor_texture.cpp
  texel_shader.cpp
  ttex.cpp
  tucker.cpp)
target_link_libraries(btf_fitting PUBLIC btf_dataset Eigen3::Eigen TBB::tbb)

btf_add_tests(fitting_tests block_kernels_test.cpp completion_test.cpp evaluation_test.cpp interpolation_test.cpp ring_interpolation_test.cpp synthesis_test.cpp
  texel_shader_test.cpp
  ttex_test.cpp tucker_test.cpp LIBS btf_fitting)
