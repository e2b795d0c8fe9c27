add_library(teamgrasp_precompute STATIC
  kinematics.cpp
)
add_library(teamgrasp::precompute ALIAS teamgrasp_precompute)
target_include_directories(teamgrasp_precompute PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(teamgrasp_precompute PUBLIC teamgrasp_formats Eigen3::Eigen)
