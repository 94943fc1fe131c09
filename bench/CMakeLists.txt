# Benchmarks are added here.
add_executable(bench_render render_bench.cpp)
target_link_libraries(bench_render PRIVATE btf_simulator btf_rig)
add_executable(bench_fit fit_bench.cpp)
target_link_libraries(bench_fit PRIVATE btf_fitting)
target_compile_definitions(bench_fit PRIVATE BTF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
