# The motion stage (motion/): paths between operations with OMPL, on the
# precompute's collision model, and the team's timeline. OMPL's headers stay in
# move.cpp.
add_library(teamgrasp_motion STATIC world.cpp move.cpp timeline.cpp)
add_library(teamgrasp::motion ALIAS teamgrasp_motion)
target_include_directories(teamgrasp_motion PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(teamgrasp_motion SYSTEM PRIVATE ${OMPL_INCLUDE_DIRS})
target_link_libraries(teamgrasp_motion
  PUBLIC teamgrasp_formats teamgrasp_precompute
  PRIVATE ${OMPL_LIBRARIES} TBB::tbb ${OCTOMAP_LIBRARIES})
