add_library(teamgrasp_precompute STATIC
  kinematics.cpp
  obb.cpp
  raycast.cpp
  grasps.cpp
  wrench.cpp
  numeric_ik.cpp
  ik.cpp
  collision.cpp
  pipeline.cpp
  progress.cpp
  reach.cpp
  pairs.cpp
  regrasp.cpp
  cell.cpp
  estimate.cpp
)
add_library(teamgrasp::precompute ALIAS teamgrasp_precompute)
target_include_directories(teamgrasp_precompute PUBLIC ${PROJECT_SOURCE_DIR} ${OCTOMAP_INCLUDE_DIRS})
target_link_libraries(teamgrasp_precompute
  PUBLIC teamgrasp_formats Eigen3::Eigen
  PRIVATE embree ${OCTOMAP_LIBRARIES} TBB::tbb Ceres::ceres)

# The database as a whole: the cache writer, shards, merge and --reuse
# (nlohmann-json for the keys' canonical problem text, confined here).
add_library(teamgrasp_database STATIC database.cpp keys.cpp frame.cpp shards.cpp)
target_link_libraries(teamgrasp_database PUBLIC teamgrasp_precompute teamgrasp_formats PRIVATE nlohmann_json::nlohmann_json)

# The offline stage on MPI ranks (only with MPI; see the top-level CMakeLists).
if(MPI_CXX_FOUND)
  add_library(teamgrasp_distributed STATIC distributed.cpp)
  target_link_libraries(teamgrasp_distributed PUBLIC teamgrasp_database MPI::MPI_CXX)
endif()
