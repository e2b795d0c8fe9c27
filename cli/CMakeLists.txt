add_executable(teamgrasp
  main.cpp
  cmd_check.cpp
)
target_link_libraries(teamgrasp PRIVATE teamgrasp_formats teamgrasp_precompute teamgrasp_planner
  CLI11::CLI11 nlohmann_json::nlohmann_json)
