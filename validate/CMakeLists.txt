# The independent plan checker: FCL on the problem's shapes, link poses by
# KDL from the URDF (kdl_parser), geometry from the URDF's own <collision>
# elements. It links nothing of precompute/ (validate/robot.hpp).
find_package(fcl REQUIRED)
find_package(orocos_kdl REQUIRED)
find_library(KDL_PARSER_LIBRARY kdl_parser REQUIRED)  # Debian's libkdl-parser-dev
find_path(KDL_PARSER_INCLUDE_DIR kdl_parser/kdl_parser.hpp REQUIRED)
add_library(teamgrasp_validate STATIC validate.cpp robot.cpp wrench.cpp scene.cpp motions.cpp)
target_include_directories(teamgrasp_validate PUBLIC ${PROJECT_SOURCE_DIR} ${OCTOMAP_INCLUDE_DIRS}
                           PRIVATE ${KDL_PARSER_INCLUDE_DIR} ${orocos_kdl_INCLUDE_DIRS})
target_link_libraries(teamgrasp_validate PUBLIC teamgrasp_formats fcl ${OCTOMAP_LIBRARIES}
                      PRIVATE ${KDL_PARSER_LIBRARY} ${orocos_kdl_LIBRARIES} urdfdom::urdfdom_model)
