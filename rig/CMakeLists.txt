add_library(btf_rig
  motion.cpp
  sampling.cpp)
target_link_libraries(btf_rig PUBLIC btf_core)

btf_add_tests(rig_tests motion_test.cpp sampling_test.cpp LIBS btf_rig)
