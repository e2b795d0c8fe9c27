find_package(benchmark REQUIRED)
add_executable(bench_kernels kernels.cpp)
target_link_libraries(bench_kernels PRIVATE teamgrasp_precompute teamgrasp_planner benchmark::benchmark)
target_compile_definitions(bench_kernels PRIVATE TEAMGRASP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
