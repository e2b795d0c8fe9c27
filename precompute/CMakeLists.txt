add_library(teamgrasp_precompute STATIC
  kinematics.cpp
  obb.cpp
  raycast.cpp
  grasps.cpp
  ik.cpp
  collision.cpp
  pipeline.cpp
  reach.cpp
  pairs.cpp
  regrasp.cpp
)
add_library(teamgrasp::precompute ALIAS teamgrasp_precompute)
target_include_directories(teamgrasp_precompute PUBLIC ${PROJECT_SOURCE_DIR} ${OCTOMAP_INCLUDE_DIRS})
target_link_libraries(teamgrasp_precompute
  PUBLIC teamgrasp_formats Eigen3::Eigen
  PRIVATE embree ${OCTOMAP_LIBRARIES} TBB::tbb Ceres::ceres)
