add_library(btf_core
  atomic_file.cpp
  direction.cpp
  image.cpp
  progress.cpp
  sampling.cpp
  yaml_fields.cpp
  yaml_text.cpp)
target_include_directories(btf_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(btf_core PUBLIC fmt::fmt yaml-cpp PkgConfig::OIIO Threads::Threads)

btf_add_tests(core_tests direction_test.cpp image_test.cpp progress_test.cpp yaml_fields_test.cpp
  yaml_text_test.cpp sampling_test.cpp LIBS btf_core)
