find_package(benchmark REQUIRED)
find_package(fcl REQUIRED)
# The hard instances (bench/instances): the top-level CMakeLists.txt may add
# them for the tests alone; here only when it has not.
if(NOT TARGET teamgrasp_hard_instances)
  add_subdirectory(instances)
endif()
add_executable(bench_kernels kernels.cpp)
target_link_libraries(bench_kernels PRIVATE teamgrasp_precompute teamgrasp_planner teamgrasp_oracles benchmark::benchmark TBB::tbb)
target_compile_definitions(bench_kernels PRIVATE TEAMGRASP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The benchmark driver (teamgrasp-bench): links everything, like the CLI.
add_executable(teamgrasp-bench driver/main.cpp driver/report.cpp driver/paper.cpp driver/blocks.cpp driver/csp.cpp driver/scaling.cpp
  driver/regrasp.cpp driver/render.cpp driver/hard.cpp driver/cells.cpp driver/motion.cpp driver/online.cpp)
target_link_libraries(teamgrasp-bench PRIVATE teamgrasp_precompute teamgrasp_planner teamgrasp_formats
  teamgrasp_plan_output teamgrasp_validate teamgrasp_render teamgrasp_motion
  teamgrasp_oracles teamgrasp_hard_instances CLI11::CLI11 nlohmann_json::nlohmann_json TBB::tbb urdfdom::urdfdom_model)
target_compile_definitions(teamgrasp-bench PRIVATE
  TEAMGRASP_BIN="$<TARGET_FILE:teamgrasp>" TEAMGRASP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  BENCH_ONLINE_BIN="$<TARGET_FILE:bench_online>" BENCH_PLANNER_BIN="$<TARGET_FILE:bench_planner>")
add_dependencies(teamgrasp-bench teamgrasp bench_online bench_planner)
