find_package(GTest REQUIRED)
find_package(orocos_kdl REQUIRED)   # independent oracle for kinematics
find_package(fcl REQUIRED)          # independent oracle for geometry
include(GoogleTest)

add_library(teamgrasp_testutil STATIC testutil.cpp)
target_include_directories(teamgrasp_testutil PUBLIC ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(teamgrasp_testutil PUBLIC
  TEAMGRASP_BIN="$<TARGET_FILE:teamgrasp>"
  TEAMGRASP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(teamgrasp_testutil PUBLIC GTest::gtest nlohmann_json::nlohmann_json)

function(teamgrasp_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE teamgrasp_testutil GTest::gtest_main)
  add_dependencies(${name} teamgrasp)
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
endfunction()

teamgrasp_test(test_problem formats/test_problem.cpp formats/test_bad_inputs.cpp)
target_link_libraries(test_problem PRIVATE teamgrasp_formats)

teamgrasp_test(test_robot_model formats/test_robot_model.cpp)
target_link_libraries(test_robot_model PRIVATE teamgrasp_formats)

teamgrasp_test(test_kinematics precompute/test_kinematics.cpp)
target_link_libraries(test_kinematics PRIVATE teamgrasp_precompute teamgrasp_oracles)

teamgrasp_test(test_grasps precompute/test_grasps.cpp)
target_link_libraries(test_grasps PRIVATE teamgrasp_precompute fcl)

teamgrasp_test(test_ik precompute/test_ik.cpp precompute/chair_cache.cpp)
target_link_libraries(test_ik PRIVATE teamgrasp_precompute teamgrasp_oracles)

teamgrasp_test(test_collision precompute/test_collision.cpp)
target_link_libraries(test_collision PRIVATE teamgrasp_precompute teamgrasp_oracles ${OCTOMAP_LIBRARIES})
target_include_directories(test_collision PRIVATE ${OCTOMAP_INCLUDE_DIRS})

teamgrasp_test(test_cache formats/test_cache.cpp precompute/chair_cache.cpp)
target_link_libraries(test_cache PRIVATE teamgrasp_cache)

# The online path's speed-ups against independent builds: Debian's libxxhash
# (the oracle for the AVX2 checksum), the C library's heap, the plan command.
find_library(XXHASH_LIBRARY xxhash REQUIRED)
teamgrasp_test(test_online_path formats/test_online_path.cpp precompute/chair_cache.cpp)
target_link_libraries(test_online_path PRIVATE teamgrasp_cache ${XXHASH_LIBRARY})

teamgrasp_test(test_pairs precompute/test_pairs.cpp precompute/chair_cache.cpp)
target_link_libraries(test_pairs PRIVATE teamgrasp_precompute teamgrasp_oracles)

teamgrasp_test(test_database precompute/test_database.cpp)
target_link_libraries(test_database PRIVATE teamgrasp_cache)
add_dependencies(test_database teamgrasp-offline)

# teamgrasp-precompute-mpi against the single-process precompute (only with MPI).
if(MPI_CXX_FOUND)
  add_test(NAME precompute_mpi
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/precompute/check_mpi.sh $<TARGET_FILE:teamgrasp>
                   $<TARGET_FILE:teamgrasp-precompute-mpi> ${MPIEXEC_EXECUTABLE} ${PROJECT_SOURCE_DIR})
  set_tests_properties(precompute_mpi PROPERTIES TIMEOUT 600)
endif()

teamgrasp_test(test_regrasp precompute/test_regrasp.cpp)
target_link_libraries(test_regrasp PRIVATE teamgrasp_precompute teamgrasp_oracles)

teamgrasp_test(test_end_to_end examples/test_end_to_end.cpp precompute/chair_cache.cpp)
target_link_libraries(test_end_to_end PRIVATE ${OCTOMAP_LIBRARIES})
target_include_directories(test_end_to_end PRIVATE ${OCTOMAP_INCLUDE_DIRS})
if(TEAMGRASP_BUILD_BENCH)
  add_dependencies(test_end_to_end teamgrasp-bench)
endif()

teamgrasp_test(test_table examples/test_table.cpp)
add_dependencies(test_table make_table_meshes)

teamgrasp_test(test_chair examples/test_chair.cpp)
target_link_libraries(test_chair PRIVATE teamgrasp_formats teamgrasp_oracles)

teamgrasp_test(test_solvers planner/test_solvers.cpp)
target_link_libraries(test_solvers PRIVATE teamgrasp_planner)

teamgrasp_test(test_team planner/test_team.cpp)
target_link_libraries(test_team PRIVATE teamgrasp_planner)

teamgrasp_test(test_validate validate/test_validate.cpp precompute/chair_cache.cpp)
target_link_libraries(test_validate PRIVATE teamgrasp_validate)

# The motion stage against validate's independent check of motions.
teamgrasp_test(test_motion motion/test_motion.cpp precompute/chair_cache.cpp)
target_link_libraries(test_motion PRIVATE teamgrasp_motion teamgrasp_validate)

teamgrasp_test(test_bitset planner/test_bitset.cpp)
target_link_libraries(test_bitset PRIVATE teamgrasp_planner)

teamgrasp_test(test_render render/test_render.cpp precompute/chair_cache.cpp)
target_link_libraries(test_render PRIVATE teamgrasp_render teamgrasp_formats ${OCTOMAP_LIBRARIES})
target_include_directories(test_render PRIVATE ${OCTOMAP_INCLUDE_DIRS})

# The planner links alone: a program that uses only teamgrasp_planner must not
# pull in Embree, OctoMap, Ceres or assimp.
add_executable(planner_isolation planner/planner_isolation.cpp)
target_link_libraries(planner_isolation PRIVATE teamgrasp_planner)
add_test(NAME planner_links_no_geometry_stack
  COMMAND ${CMAKE_COMMAND} -DBIN=$<TARGET_FILE:planner_isolation> -P ${CMAKE_CURRENT_SOURCE_DIR}/planner/check_isolation.cmake)
# The installed CMake package: install into a fresh prefix, build a consumer
# project against it, plan the chair's coarse cache through the public API.
add_test(NAME install_consumer_project
  COMMAND ${CMAKE_COMMAND} -DBUILD=${PROJECT_BINARY_DIR} -DSRC=${PROJECT_SOURCE_DIR}
          -DWORK=${CMAKE_CURRENT_BINARY_DIR}/install_test -P ${CMAKE_CURRENT_SOURCE_DIR}/install/check_install.cmake)
set_tests_properties(install_consumer_project PROPERTIES TIMEOUT 600)
add_test(NAME lean_plan_executable
  COMMAND ${CMAKE_COMMAND} -DBIN=$<TARGET_FILE:teamgrasp> -P ${CMAKE_CURRENT_SOURCE_DIR}/planner/check_lean_plan.cmake)

# The viewer page and the glTF export (tests/viewer): the page generator, the
# chair's .glb through the Khronos validator (npm's gltf-validator, installed
# by the viewer build), and the chair's page in headless Chromium (skipped
# without it, except under CI=true).
teamgrasp_test(test_viewer viewer/test_viewer.cpp precompute/chair_cache.cpp)
target_link_libraries(test_viewer PRIVATE teamgrasp_viewer)
target_compile_definitions(test_viewer PRIVATE
  TEAMGRASP_NODE="${TEAMGRASP_NODE}"
  TEAMGRASP_VIEWER_NODE_MODULES="${TEAMGRASP_VIEWER_NODE_MODULES}")

# The precompute's estimate: refused up front, allocation failure as exit 2.
teamgrasp_test(test_estimate examples/test_estimate.cpp)

# 3,000 variables (a balanced tree of 1,500 operations) at the coarse
# resolution: check, precompute, inspect, plan to a proven optimum, validate.
teamgrasp_test(test_long_sequence examples/test_long_sequence.cpp)

# Faults while writing: full disk and read-only folders (tmpfs mounts; root only).
teamgrasp_test(test_faults faults/test_faults.cpp precompute/chair_cache.cpp)

# Hostile caches (consistent checksums, inconsistent contents; changed within
# range) and plan files: exit 2 naming the file and the section (issue 12).
teamgrasp_test(test_cache_catalogue formats/test_cache_catalogue.cpp precompute/chair_cache.cpp)
target_link_libraries(test_cache_catalogue PRIVATE teamgrasp_cache teamgrasp_planner)

# The bad-input catalogue (issue 12): problem files, URDFs, meshes and OctoMap
# files that must all give exit 2 naming the file; and stale temporaries.
teamgrasp_test(test_catalogue formats/test_catalogue.cpp)
target_link_libraries(test_catalogue PRIVATE teamgrasp_formats)

# Robots as published (examples/robots/youbot_mesh, examples/mesh_team): mesh
# coordinates, validate's KDL kinematics against the precompute's, the pad
# rule in both stages, the mixed team planned and validated.
teamgrasp_test(test_mesh_robot examples/test_mesh_robot.cpp)
target_link_libraries(test_mesh_robot PRIVATE teamgrasp_validate teamgrasp_precompute)

# The grasp-wrench model: the precompute's filter, validate's own computation
# and a brute-force check of the limit surface.
teamgrasp_test(test_wrench precompute/test_wrench.cpp)
target_link_libraries(test_wrench PRIVATE teamgrasp_precompute teamgrasp_validate)

# Progress lines for a log: the estimate, the reporter, precompute into a pipe.
teamgrasp_test(test_progress precompute/test_progress.cpp)
target_link_libraries(test_progress PRIVATE teamgrasp_precompute)

# The numeric IK on 6- to 8-joint chains (TRAC-IK's protocol, KDL's FK as the judge).
teamgrasp_test(test_numeric_ik precompute/test_numeric_ik.cpp)
target_link_libraries(test_numeric_ik PRIVATE teamgrasp_precompute teamgrasp_oracles)

# The 8-joint chair: the numeric IK's values at any thread count, a valid plan.
teamgrasp_test(test_torso_chair examples/test_torso_chair.cpp)

# Arms of 9, 12, 16 and 17 joints (tests/data/long_arms); scripts/asan-long-arms.sh
# runs it again against the AddressSanitizer build of the command.
teamgrasp_test(test_long_arms examples/test_long_arms.cpp)

# docs/porting.md: its shell blocks run as written (the mesh robot from its
# URDF to two validated plans).
teamgrasp_test(test_porting_guide examples/test_porting_guide.cpp)
# The rough edges of porting: check's joint table, missing meshes.
teamgrasp_test(test_porting_edges examples/test_porting_edges.cpp)

# The online planner object and its changes (tests/planner/test_online.cpp).
teamgrasp_test(test_online planner/test_online.cpp precompute/chair_cache.cpp)
target_link_libraries(test_online PRIVATE teamgrasp_online teamgrasp_precompute teamgrasp_oracles)

# The Python module's pytest suite (python/tests), when the module is built.
if(TARGET teamgrasp_python)
  add_test(NAME PythonModule.Pytest
           COMMAND ${TEAMGRASP_PYTHON} -m pytest -q -p no:cacheprovider ${PROJECT_SOURCE_DIR}/python/tests)
  set_tests_properties(PythonModule.Pytest PROPERTIES
    ENVIRONMENT "PYTHONPATH=${TEAMGRASP_PYTHON_MODULE_DIR};TEAMGRASP_CLI=$<TARGET_FILE:teamgrasp>"
    TIMEOUT 600)
endif()
