# The cache reader/writer depends on the standard library only, so that the
# online planner can link it alone (teamgrasp_cache); the rest of the file
# formats (problem JSON, URDF, meshes) form teamgrasp_formats.
add_library(teamgrasp_cache STATIC cache.cpp temporaries.cpp)
add_library(teamgrasp::cache ALIAS teamgrasp_cache)
target_include_directories(teamgrasp_cache PUBLIC ${PROJECT_SOURCE_DIR})

add_library(teamgrasp_formats STATIC
  error.cpp
  atomic_write.cpp
  pose.cpp
  json_reader.cpp
  mesh.cpp
  robot_model.cpp
  problem.cpp
  plan.cpp
  input_hash.cpp
  output_path.cpp
  input_file.cpp
)
add_library(teamgrasp::formats ALIAS teamgrasp_formats)
target_include_directories(teamgrasp_formats PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(teamgrasp_formats
  PUBLIC Eigen3::Eigen teamgrasp_cache
  PRIVATE nlohmann_json::nlohmann_json urdfdom::urdfdom_model assimp::assimp)
