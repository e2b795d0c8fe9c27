# bench_online: the online path on a cache (bench/README.md, "online").
add_executable(bench_online online.cpp ../driver/report.cpp)
target_include_directories(bench_online PRIVATE ../driver)
target_link_libraries(bench_online PRIVATE teamgrasp_planner teamgrasp_plan_output teamgrasp_plan_io
  CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_definitions(bench_online PRIVATE
  TEAMGRASP_BIN="$<TARGET_FILE:teamgrasp>" TEAMGRASP_OFFLINE_BIN="$<TARGET_FILE:teamgrasp-offline>"
  TEAMGRASP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(bench_online teamgrasp teamgrasp-offline)

# bench_planner: the Planner object and the planning service (bench/README.md, "planner").
add_executable(bench_planner planner_bench.cpp ../driver/report.cpp)
target_include_directories(bench_planner PRIVATE ../driver)
target_link_libraries(bench_planner PRIVATE teamgrasp_online CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_definitions(bench_planner PRIVATE TEAMGRASP_BIN="$<TARGET_FILE:teamgrasp>")
add_dependencies(bench_planner teamgrasp teamgrasp-offline)
