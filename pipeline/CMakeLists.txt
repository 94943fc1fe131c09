# The end-to-end run and its report, and shapes ray traced with a TensorTexture (btf animate).
add_library(btf_pipeline
  animate.cpp
  heldout_examples.cpp
  perspective_pipeline.cpp
  pipeline.cpp
  report.cpp
  svg_chart.cpp)
target_link_libraries(btf_pipeline PUBLIC btf_capture btf_fitting btf_simulator btf_rig)

btf_add_tests(pipeline_tests pipeline_test.cpp heldout_examples_test.cpp svg_chart_test.cpp LIBS btf_pipeline)
btf_add_tests(animate_tests animate_test.cpp LIBS btf_pipeline)
btf_add_tests(perspective_pipeline_tests perspective_pipeline_test.cpp LIBS btf_pipeline)
if(TARGET perspective_pipeline_tests)
  add_dependencies(perspective_pipeline_tests btf)
endif()
if(TARGET animate_tests)
  add_dependencies(animate_tests btf)
endif()
