# Benchmarks are added here.
add_executable(bench_planner planner_bench.cpp)
target_link_libraries(bench_planner PRIVATE btf_rig)
