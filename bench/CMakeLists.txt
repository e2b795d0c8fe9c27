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

# The IK, collision and precompute blocks, the report helpers and the chair's
# cache, compiled once for teamgrasp-bench and bench_ik.
add_library(teamgrasp_bench_blocks OBJECT driver/blocks.cpp driver/report.cpp driver/paper.cpp)
target_link_libraries(teamgrasp_bench_blocks PUBLIC teamgrasp_precompute teamgrasp_planner teamgrasp_formats teamgrasp_oracles
  CLI11::CLI11 nlohmann_json::nlohmann_json TBB::tbb urdfdom::urdfdom_model)
target_compile_definitions(teamgrasp_bench_blocks PRIVATE
  TEAMGRASP_BIN="$<TARGET_FILE:teamgrasp>" TEAMGRASP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# The benchmark driver (teamgrasp-bench): links everything, like the CLI.
add_executable(teamgrasp-bench driver/main.cpp $<TARGET_OBJECTS:teamgrasp_bench_blocks> driver/csp.cpp driver/scaling.cpp
  driver/regrasp.cpp driver/render.cpp driver/hard.cpp driver/cells.cpp driver/motion.cpp driver/online.cpp)
target_link_libraries(teamgrasp-bench PRIVATE teamgrasp_precompute teamgrasp_planner teamgrasp_formats
  teamgrasp_plan_output teamgrasp_validate teamgrasp_render teamgrasp_motion
  teamgrasp_oracles teamgrasp_hard_instances CLI11::CLI11 nlohmann_json::nlohmann_json TBB::tbb urdfdom::urdfdom_model)
target_compile_definitions(teamgrasp-bench PRIVATE
  TEAMGRASP_BIN="$<TARGET_FILE:teamgrasp>" TEAMGRASP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  BENCH_ONLINE_BIN="$<TARGET_FILE:bench_online>" BENCH_PLANNER_BIN="$<TARGET_FILE:bench_planner>"
  BENCH_IK_BIN="$<TARGET_FILE:bench_ik>")
add_dependencies(teamgrasp-bench teamgrasp bench_online bench_planner bench_ik)

# bench_ik: teamgrasp-bench ik without OMPL in the process (driver/ik_main.cpp says why).
add_executable(bench_ik driver/ik_main.cpp $<TARGET_OBJECTS:teamgrasp_bench_blocks>)
target_link_libraries(bench_ik PRIVATE teamgrasp_precompute teamgrasp_planner teamgrasp_formats teamgrasp_oracles
  CLI11::CLI11 nlohmann_json::nlohmann_json TBB::tbb urdfdom::urdfdom_model)
add_dependencies(bench_ik teamgrasp)
