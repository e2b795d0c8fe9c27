# The cache reader/writer depends on the standard library only, so that the
# online planner can link it alone (teamgrasp_cache); the rest of the file
# formats (problem JSON, URDF, meshes) form teamgrasp_formats.
add_library(teamgrasp_cache STATIC cache.cpp cache_view.cpp temporaries.cpp cell_geometry.cpp)
# The checksum's AVX2 build, picked at run time on processors that have it.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$" AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_sources(teamgrasp_cache PRIVATE checksum_avx2.cpp)
  set_source_files_properties(checksum_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2")
  target_compile_definitions(teamgrasp_cache PRIVATE TEAMGRASP_CHECKSUM_AVX2)
endif()
add_library(teamgrasp::cache ALIAS teamgrasp_cache)
target_include_directories(teamgrasp_cache PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<INSTALL_INTERFACE:include/teamgrasp>)
set_target_properties(teamgrasp_cache PROPERTIES EXPORT_NAME cache)

# What the online planner writes and checks besides the cache (errors, poses,
# the plan file, atomic writes, output paths): Eigen and nlohmann-json, both
# header-only, so that `teamgrasp plan` loads none of the geometry stack.
add_library(teamgrasp_plan_io STATIC
  error.cpp
  atomic_write.cpp
  pose.cpp
  json_reader.cpp
  plan.cpp
  motions.cpp
  output_path.cpp
  input_file.cpp
)
add_library(teamgrasp::plan_io ALIAS teamgrasp_plan_io)
target_include_directories(teamgrasp_plan_io PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<INSTALL_INTERFACE:include/teamgrasp>)
set_target_properties(teamgrasp_plan_io PROPERTIES EXPORT_NAME plan_io)
target_link_libraries(teamgrasp_plan_io PUBLIC Eigen3::Eigen teamgrasp_cache PRIVATE nlohmann_json::nlohmann_json)

# The joint-tree check before urdfdom reads the URDF with tinyxml, the parser
# urdfdom itself uses (libtinyxml-dev, a dependency of liburdfdom-dev).
find_library(TINYXML_LIBRARY tinyxml REQUIRED)
# Qhull's reentrant C library (Debian's libqhull-dev), the project's one
# convex hull; found by name because its CMake package is not shipped everywhere.
find_path(QHULL_R_INCLUDE_DIR libqhull_r/qhull_ra.h REQUIRED)
find_library(QHULL_R_LIBRARY NAMES qhull_r REQUIRED)
add_library(teamgrasp_formats STATIC
  convex_hull.cpp
  mesh.cpp
  robot_model.cpp
  problem.cpp
  input_hash.cpp
)
add_library(teamgrasp::formats ALIAS teamgrasp_formats)
target_include_directories(teamgrasp_formats PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(teamgrasp_formats
  PUBLIC Eigen3::Eigen teamgrasp_cache teamgrasp_plan_io
  PRIVATE nlohmann_json::nlohmann_json urdfdom::urdfdom_model assimp::assimp ${TINYXML_LIBRARY} ${QHULL_R_LIBRARY})
target_include_directories(teamgrasp_formats PRIVATE ${QHULL_R_INCLUDE_DIR})
