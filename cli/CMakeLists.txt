find_package(fcl REQUIRED)  # validate re-checks plans with FCL
# teamgrasp-offline: every subcommand (the offline stages, inspect, validate,
# export, render, view, and plan too).
add_executable(teamgrasp-offline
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
  cmd_serve.cpp
  cmd_motion.cpp
)
target_link_libraries(teamgrasp-offline PRIVATE teamgrasp_motion teamgrasp_service teamgrasp_online teamgrasp_formats teamgrasp_database teamgrasp_precompute teamgrasp_planner teamgrasp_plan_output teamgrasp_validate teamgrasp_render teamgrasp_viewer
  CLI11::CLI11 nlohmann_json::nlohmann_json fcl ${OCTOMAP_LIBRARIES})
target_include_directories(teamgrasp-offline PRIVATE ${OCTOMAP_INCLUDE_DIRS})

# teamgrasp: the entry point. It runs `plan` itself, linking only the planner,
# the cache reader and the plan writer (checked by the lean_plan test), and
# hands every other command line to teamgrasp-offline beside it.
add_executable(teamgrasp front.cpp cmd_plan.cpp)
target_link_libraries(teamgrasp PRIVATE teamgrasp_online teamgrasp_planner teamgrasp_plan_output teamgrasp_plan_io
  CLI11::CLI11 nlohmann_json::nlohmann_json)
add_dependencies(teamgrasp teamgrasp-offline)
# Optionally linked statically (bench/README.md, "online", measures what it
# saves a process that plans once); off by default: the online speed lives in
# the Planner object and the service, which start once.
option(TEAMGRASP_STATIC_PLAN "Link the teamgrasp entry point (which runs plan) statically" OFF)
if(TEAMGRASP_STATIC_PLAN)
  target_link_options(teamgrasp PRIVATE -static)
endif()

# teamgrasp-precompute-mpi: the offline stage on MPI ranks (only with MPI).
if(MPI_CXX_FOUND)
  add_executable(teamgrasp-precompute-mpi precompute_mpi.cpp cmd_precompute.cpp common.cpp)
  target_link_libraries(teamgrasp-precompute-mpi PRIVATE teamgrasp_distributed teamgrasp_database teamgrasp_precompute
    teamgrasp_formats CLI11::CLI11 nlohmann_json::nlohmann_json)
endif()
