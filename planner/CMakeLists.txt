# The online planner. It links nothing of the geometry stack (checked in the
# top-level CMakeLists.txt and by the planner_isolation test).
add_library(teamgrasp_planner STATIC
  bitset.cpp
  csp.cpp
  search.cpp
  team.cpp
  complete.cpp
  min_conflicts.cpp
  anytime.cpp
  naive.cpp
  exact.cpp
  portfolio.cpp
  solver.cpp
  minizinc.cpp
  regrasp_path.cpp
  obstacles.cpp
)
add_library(teamgrasp::planner ALIAS teamgrasp_planner)
target_include_directories(teamgrasp_planner PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<INSTALL_INTERFACE:include/teamgrasp>)
set_target_properties(teamgrasp_planner PROPERTIES EXPORT_NAME planner)
find_package(Threads REQUIRED)
target_link_libraries(teamgrasp_planner PUBLIC teamgrasp_cache Threads::Threads)

# The plan file of a result (robot identities, configurations, regrasp
# sequences): the planner plus formats' plan writer.
add_library(teamgrasp_plan_output STATIC plan_file.cpp)
target_link_libraries(teamgrasp_plan_output PUBLIC teamgrasp_planner teamgrasp_plan_io)
set_target_properties(teamgrasp_plan_output PROPERTIES EXPORT_NAME plan_output)

# The online planner as a library (<teamgrasp/planner.hpp>): one cache, many
# requests, online changes; the plan decoded as the plan file holds it.
add_library(teamgrasp_online STATIC online.cpp)
add_library(teamgrasp::online ALIAS teamgrasp_online)
target_include_directories(teamgrasp_online PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include> $<INSTALL_INTERFACE:include/teamgrasp>)
set_target_properties(teamgrasp_online PROPERTIES EXPORT_NAME online)
target_link_libraries(teamgrasp_online PUBLIC teamgrasp_plan_output)

# The planning service (`teamgrasp serve`): Planners behind a Unix socket.
add_library(teamgrasp_service STATIC service.cpp)
target_link_libraries(teamgrasp_service PUBLIC teamgrasp_online PRIVATE nlohmann_json::nlohmann_json)
