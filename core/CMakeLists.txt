add_library(btf_core
  atomic_file.cpp
  capture_header.cpp
  clock.cpp
  direction.cpp
  direction_list_yaml.cpp
  drawing.cpp
  exr_header_check.cpp
  gif.cpp
  image.cpp
  image_ops.cpp
  progress.cpp
  sampling.cpp
  srgb.cpp
  svg.cpp
  yaml_fields.cpp
  yaml_text.cpp)
target_include_directories(btf_core PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(btf_core PUBLIC fmt::fmt yaml-cpp PkgConfig::btfkit_oiio Threads::Threads)

# MPI (OpenMPI from Debian), optional: the distributed fit and render-only capture build on it.
find_package(MPI COMPONENTS CXX QUIET)
if(MPI_CXX_FOUND)
  add_library(btf_mpi STATIC mpi_session.cpp)
  target_link_libraries(btf_mpi PUBLIC btf_core MPI::MPI_CXX)
  target_compile_definitions(btf_mpi PUBLIC BTF_HAVE_MPI=1)
  message(STATUS "btfkit: MPI found (${MPI_CXX_LIBRARIES}): the distributed fit and capture are built")
else()
  message(STATUS "btfkit: MPI not found: the distributed fit and capture are not built")
endif()

btf_add_tests(core_tests
  capture_header_test.cpp
  clock_test.cpp
  direction_test.cpp
  drawing_test.cpp
  gif_test.cpp
  image_ops_test.cpp
  image_test.cpp
  progress_test.cpp
  sampling_test.cpp
  srgb_test.cpp
  svg_test.cpp
  yaml_fields_test.cpp
  atomic_file_test.cpp
  yaml_text_test.cpp
  LIBS btf_core)
