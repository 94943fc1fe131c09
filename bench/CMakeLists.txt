# Benchmarks are added here.
add_executable(bench_render render_bench.cpp)
target_link_libraries(bench_render PRIVATE btf_simulator btf_rig)
add_executable(bench_fit fit_bench.cpp)
target_link_libraries(bench_fit PRIVATE btf_fitting btf_rig)
target_compile_definitions(bench_fit PRIVATE BTF_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  BTF_EXE="$<TARGET_FILE:btf>")
add_dependencies(bench_fit btf)
add_executable(bench_planner planner_bench.cpp)
target_link_libraries(bench_planner PRIVATE btf_rig)
add_executable(bench_grbl grbl_bench.cpp)
target_link_libraries(bench_grbl PRIVATE btf_rig)
add_executable(bench_capture capture_bench.cpp)
target_link_libraries(bench_capture PRIVATE btf_capture)
add_executable(bench_animate animate_bench.cpp)
target_link_libraries(bench_animate PRIVATE btf_pipeline btf_simulator btf_rig)
# The Python module's fit and synthesize against the C++ calls, both in one process (the
# interpreter embedded, importing the module from build/python).
if(TARGET btfkit_python)
  find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Embed)
  find_package(pybind11 2.6 CONFIG REQUIRED)
  add_executable(bench_python python_bench.cpp)
  target_link_libraries(bench_python PRIVATE btf_fitting pybind11::embed)
  target_compile_definitions(bench_python PRIVATE
    BTF_PYTHON_MODULE_DIR="$<TARGET_FILE_DIR:btfkit_python>" BTF_EXE="$<TARGET_FILE:btf>"
    BTF_BENCH_DIR="${CMAKE_CURRENT_BINARY_DIR}")
  add_dependencies(bench_python btfkit_python btf)
endif()
add_executable(bench_camera camera_bench.cpp)
target_link_libraries(bench_camera PRIVATE btf_capture btf_rig)
add_executable(bench_synthesis synthesis_bench.cpp)
target_link_libraries(bench_synthesis PRIVATE btf_fitting btf_rig)
add_executable(bench_out_of_core out_of_core_bench.cpp)
target_link_libraries(bench_out_of_core PRIVATE btf_fitting)
# One rank against two under mpirun (render-only capture and the fit), where btf has MPI.
find_program(BTF_BENCH_MPIEXEC NAMES mpirun mpiexec)
if(TARGET btf_mpi AND BTF_BENCH_MPIEXEC)
  add_executable(bench_mpi mpi_bench.cpp)
  target_link_libraries(bench_mpi PRIVATE btf_fitting)
  target_compile_definitions(bench_mpi PRIVATE BTF_EXE="$<TARGET_FILE:btf>"
    BTF_MPIEXEC="${BTF_BENCH_MPIEXEC}")
  add_dependencies(bench_mpi btf)
endif()
add_executable(bench_novel_directions novel_directions_bench.cpp)
target_link_libraries(bench_novel_directions PRIVATE btf_fitting btf_simulator btf_rig)
# The measured view's error per sample on the pipeline's hardest views (the pole, 75 deg).
add_executable(bench_camera_pose camera_pose_probe.cpp)
target_link_libraries(bench_camera_pose PRIVATE btf_capture btf_rig)
