add_library(btf_fitting
  basis_sheet.cpp
  block_kernels.cpp
  completion.cpp
  cross_validation.cpp
  data_tensor.cpp
  dataset_tensor.cpp
  evaluation.cpp
  float_buffer.cpp
  half_float.cpp
  interpolation.cpp
  packed_fit.cpp
  packed_source.cpp
  packed_tensor.cpp
  ring_interpolation.cpp
  synthesis.cpp
  tensor_texture.cpp
  texel_shader.cpp
  ttex.cpp
  tucker.cpp)
target_link_libraries(btf_fitting PUBLIC btf_dataset Eigen3::Eigen TBB::tbb)

btf_add_tests(fitting_tests block_kernels_test.cpp completion_test.cpp cross_validation_test.cpp evaluation_test.cpp interpolation_test.cpp packed_tensor_test.cpp ring_interpolation_test.cpp synthesis_test.cpp
  texel_shader_test.cpp
  ttex_test.cpp tucker_test.cpp LIBS btf_fitting)

# The distributed fit (fitting/mpi_fit.h), when MPI is installed (core/CMakeLists.txt).
if(TARGET btf_mpi)
  add_library(btf_mpi_fit STATIC mpi_fit.cpp)
  target_link_libraries(btf_mpi_fit PUBLIC btf_fitting btf_mpi)
endif()
