# Hard synthetic CSPs with known optima (hard.hpp) and their brute-force
# oracle (oracle.hpp): for the tests, teamgrasp-bench hard and other solvers'
# comparisons. Links only the planner.
add_library(teamgrasp_hard_instances STATIC hard.cpp oracle.cpp)
target_include_directories(teamgrasp_hard_instances PUBLIC ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(teamgrasp_hard_instances PUBLIC teamgrasp_planner)

if(TEAMGRASP_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_executable(test_hard_instances test_hard.cpp)
  target_link_libraries(test_hard_instances PRIVATE teamgrasp_hard_instances GTest::gtest_main)
  gtest_discover_tests(test_hard_instances DISCOVERY_MODE PRE_TEST WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
endif()
