# Independent oracles (KDL, FCL) shared by the tests and the benchmarks.
find_package(orocos_kdl REQUIRED)
find_package(fcl REQUIRED)
add_library(teamgrasp_oracles STATIC oracles.cpp)
target_include_directories(teamgrasp_oracles PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${orocos_kdl_INCLUDE_DIRS})
target_link_libraries(teamgrasp_oracles PUBLIC teamgrasp_formats fcl ${orocos_kdl_LIBRARIES} PRIVATE urdfdom::urdfdom_model)
