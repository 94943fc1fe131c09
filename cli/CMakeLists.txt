add_executable(btf
  main.cpp
  plan_command.cpp)
target_link_libraries(btf PRIVATE btf_rig CLI11::CLI11)
set_target_properties(btf PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_sources(btf PRIVATE render_command.cpp)
target_link_libraries(btf PRIVATE btf_simulator)
target_sources(btf PRIVATE dataset_command.cpp)
target_link_libraries(btf PRIVATE btf_acquisition)
target_sources(btf PRIVATE rig_command.cpp)
target_sources(btf PRIVATE fit_command.cpp synth_command.cpp basis_command.cpp eval_command.cpp)
target_link_libraries(btf PRIVATE btf_fitting)
target_sources(btf PRIVATE capture_command.cpp)
target_link_libraries(btf PRIVATE btf_capture)
# The end-to-end pipeline and its report, as a library the tests call.
add_library(btf_pipeline pipeline.cpp report.cpp svg_chart.cpp animation.cpp)
target_include_directories(btf_pipeline PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(btf_pipeline PUBLIC btf_capture btf_fitting btf_rig PkgConfig::OIIO fmt::fmt)
target_sources(btf PRIVATE pipeline_command.cpp)
target_link_libraries(btf PRIVATE btf_pipeline)
# btf animate: shapes ray traced with a TensorTexture (glue in btf_pipeline).
target_sources(btf_pipeline PRIVATE animate.cpp)
target_link_libraries(btf_pipeline PUBLIC btf_simulator)
target_sources(btf PRIVATE animate_command.cpp)
