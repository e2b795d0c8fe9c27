# Independent oracles (KDL, FCL) shared by the tests and the benchmarks.
# teamgrasp_precompute only for our boxes and tessellations (the FCL side's
# "same shapes as ours" configuration) and the self-collision pair policy.
find_package(orocos_kdl REQUIRED)
find_package(fcl REQUIRED)
add_library(teamgrasp_oracles STATIC oracles.cpp)
target_include_directories(teamgrasp_oracles PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${orocos_kdl_INCLUDE_DIRS})
target_link_libraries(teamgrasp_oracles PUBLIC teamgrasp_formats teamgrasp_precompute fcl ${orocos_kdl_LIBRARIES}
  PRIVATE urdfdom::urdfdom_model)
