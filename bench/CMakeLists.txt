# Benchmarks are added here.
add_executable(bench_grbl grbl_bench.cpp)
target_link_libraries(bench_grbl PRIVATE btf_rig)
