# Benchmarks are added here.
add_executable(bench_render render_bench.cpp)
target_link_libraries(bench_render PRIVATE btf_simulator btf_rig)
