# The independent plan checker (FCL on the problem's shapes).
find_package(fcl REQUIRED)
add_library(teamgrasp_validate STATIC validate.cpp)
target_include_directories(teamgrasp_validate PUBLIC ${PROJECT_SOURCE_DIR} ${OCTOMAP_INCLUDE_DIRS})
target_link_libraries(teamgrasp_validate PUBLIC teamgrasp_formats teamgrasp_precompute fcl ${OCTOMAP_LIBRARIES})
