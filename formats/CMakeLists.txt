add_library(teamgrasp_formats STATIC
  error.cpp
  pose.cpp
  json_reader.cpp
  mesh.cpp
  robot_model.cpp
  problem.cpp
)
add_library(teamgrasp::formats ALIAS teamgrasp_formats)
target_include_directories(teamgrasp_formats PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(teamgrasp_formats
  PUBLIC Eigen3::Eigen
  PRIVATE nlohmann_json::nlohmann_json urdfdom::urdfdom_model assimp::assimp)
