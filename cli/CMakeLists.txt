find_package(fcl REQUIRED)  # validate re-checks plans with FCL
add_executable(teamgrasp
  main.cpp
  common.cpp
  cmd_check.cpp
  cmd_precompute.cpp
  cmd_inspect.cpp
  cmd_plan.cpp
  cmd_validate.cpp
  cmd_export.cpp
  cmd_render.cpp
  cmd_view.cpp
)
target_link_libraries(teamgrasp PRIVATE teamgrasp_formats teamgrasp_precompute teamgrasp_planner teamgrasp_plan_output teamgrasp_validate teamgrasp_render teamgrasp_viewer
  CLI11::CLI11 nlohmann_json::nlohmann_json fcl ${OCTOMAP_LIBRARIES})
target_include_directories(teamgrasp PRIVATE ${OCTOMAP_INCLUDE_DIRS})
