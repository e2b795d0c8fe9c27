# Pictures of plans: the scene (posed robots, parts, environment), the glTF
# writer, and the Embree ray tracer with its PNG writer and text labels.
find_package(PNG REQUIRED)
find_package(Freetype REQUIRED)
add_library(teamgrasp_render STATIC
  scene.cpp
  gltf.cpp
  raytrace.cpp
  image.cpp
)
add_library(teamgrasp::render ALIAS teamgrasp_render)
target_include_directories(teamgrasp_render PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(teamgrasp_render
  PUBLIC teamgrasp_formats Eigen3::Eigen
  PRIVATE teamgrasp_precompute embree TBB::tbb ${OCTOMAP_LIBRARIES} PNG::PNG Freetype::Freetype nlohmann_json::nlohmann_json)
target_include_directories(teamgrasp_render PRIVATE ${OCTOMAP_INCLUDE_DIRS})
