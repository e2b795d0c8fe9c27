cmake_minimum_required(VERSION 3.25)
project(teamgrasp VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Multi-robot grasp planning for sequential assembly operations")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(TEAMGRASP_BUILD_TESTS "Build the GoogleTest suites" ON)
option(TEAMGRASP_BUILD_BENCH "Build the benchmarks" ON)
option(TEAMGRASP_USE_CCACHE "Use ccache when it is installed" ON)

if(TEAMGRASP_USE_CCACHE)
  find_program(TEAMGRASP_CCACHE ccache)
  if(TEAMGRASP_CCACHE)
    set(CMAKE_CXX_COMPILER_LAUNCHER ${TEAMGRASP_CCACHE})
  endif()
endif()

# Every dependency comes from Debian's packages (scripts/install-deps.sh).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(embree 3 REQUIRED)
find_package(octomap REQUIRED)
find_package(TBB REQUIRED)
find_package(Ceres REQUIRED)
find_package(urdfdom REQUIRED)
find_package(assimp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
# OMPL (Debian's libompl-dev) plans the motions between operations (motion/).
find_package(ompl REQUIRED)

# MPI (Open MPI from Debian, scripts/install-deps.sh --mpi) is optional: with
# it, teamgrasp-precompute-mpi is built (and tested); teamgrasp and
# teamgrasp-offline never link it.
option(TEAMGRASP_MPI "Build teamgrasp-precompute-mpi when MPI is found" ON)
if(TEAMGRASP_MPI)
  set(MPI_CXX_SKIP_MPICXX TRUE)  # the C API only, from C++ (no deprecated C++ bindings)
  find_package(MPI COMPONENTS CXX QUIET)
endif()
if(MPI_CXX_FOUND)
  message(STATUS "teamgrasp: MPI found (${MPI_CXX_VERSION}): building teamgrasp-precompute-mpi")
elseif(NOT TEAMGRASP_MPI)
  message(STATUS "teamgrasp: TEAMGRASP_MPI is off: teamgrasp-precompute-mpi is not built")
else()
  message(STATUS "teamgrasp: MPI not found: teamgrasp-precompute-mpi is not built (scripts/install-deps.sh --mpi)")
endif()

add_compile_options(-Wall -Wextra -Wno-unused-parameter)
# The build is warning-free; CI keeps it so (scripts/build.sh turns this on
# when CI=true).
option(TEAMGRASP_WERROR "Treat compiler warnings as errors" OFF)
if(TEAMGRASP_WERROR)
  add_compile_options(-Werror)
endif()

add_subdirectory(formats)
add_subdirectory(precompute)
add_subdirectory(planner)
add_subdirectory(validate)
add_subdirectory(motion)
add_subdirectory(render)
add_subdirectory(viewer)
add_subdirectory(cli)
add_subdirectory(python)
add_subdirectory(examples)

# The planner must stay linkable alone on a robot's online computer: it may
# depend on the cache reader only, never on the geometry stack.
get_target_property(_planner_links teamgrasp_planner LINK_LIBRARIES)
foreach(_lib IN LISTS _planner_links)
  if(_lib MATCHES "embree|octomap|octomath|[Cc]eres|assimp|teamgrasp_precompute")
    message(FATAL_ERROR "teamgrasp_planner must not link ${_lib}")
  endif()
endforeach()

# Installation: the tool (teamgrasp and teamgrasp-offline, side by side in
# bin/) and, for programs that plan online from caches, the planner and the
# Planner as a CMake package: find_package(teamgrasp) gives teamgrasp::online
# (docs/install.md).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
install(TARGETS teamgrasp teamgrasp-offline RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
if(MPI_CXX_FOUND)
  install(TARGETS teamgrasp-precompute-mpi RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
# The installed API is the Planner (<teamgrasp/planner.hpp>) and the plan it
# hands out (<teamgrasp/formats/plan.hpp>, with the pose type); the planner's
# internals, the cache writers and the searches' headers stay in the tree.
# The static libraries behind it are exported as link dependencies.
install(TARGETS teamgrasp_online teamgrasp_plan_output teamgrasp_planner teamgrasp_plan_io teamgrasp_cache
        EXPORT teamgraspTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(FILES planner/include/teamgrasp/planner.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/teamgrasp)
install(FILES formats/plan.hpp formats/pose.hpp formats/atomic_write.hpp formats/temporaries.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/teamgrasp/formats)
install(EXPORT teamgraspTargets NAMESPACE teamgrasp:: FILE teamgraspTargets.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/teamgrasp)
configure_package_config_file(cmake/teamgraspConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/teamgraspConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/teamgrasp)
# 0.x: a minor version may change the API, so only the same 0.MINOR matches.
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/teamgraspConfigVersion.cmake
                                 VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/teamgraspConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/teamgraspConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/teamgrasp)

if(TEAMGRASP_BUILD_TESTS OR TEAMGRASP_BUILD_BENCH)
  add_subdirectory(tests/oracles)  # KDL and FCL references for the tests and benchmarks
endif()
if(TEAMGRASP_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
# The hard instances and their oracle: the tests' HardInstances suite and teamgrasp-bench hard.
if(TEAMGRASP_BUILD_TESTS OR TEAMGRASP_BUILD_BENCH)
  add_subdirectory(bench/instances)
endif()
if(TEAMGRASP_BUILD_BENCH)
  add_subdirectory(bench)
  add_subdirectory(bench/online)  # bench_online: the online path (bench/README.md)
endif()
