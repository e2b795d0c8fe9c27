# libFuzzer targets for the cache reader and the problem loader, built apart
# from the main project (never part of the default build):
#
#   cmake -S fuzz -B build-fuzz -G Ninja -DCMAKE_CXX_COMPILER=clang++-14
#   cmake --build build-fuzz -j2
#
# The project's formats, cache and planner sources are compiled here again
# with -fsanitize=fuzzer-no-link,address,undefined; the targets link
# -fsanitize=fuzzer,address,undefined. fuzz/run.sh does all of this.
cmake_minimum_required(VERSION 3.25)
project(teamgrasp_fuzz LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "the fuzz targets need clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++-14")
endif()
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()
find_program(TEAMGRASP_CCACHE ccache)
if(TEAMGRASP_CCACHE)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${TEAMGRASP_CCACHE})
endif()

get_filename_component(ROOT "${CMAKE_CURRENT_SOURCE_DIR}/.." ABSOLUTE)
set(SAN -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(urdfdom REQUIRED)
find_package(assimp REQUIRED)
find_library(TINYXML_LIBRARY tinyxml REQUIRED)  # the parser urdfdom uses (libtinyxml-dev)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
# Qhull's reentrant C library (formats/convex_hull.cpp), as the main build finds it.
find_path(QHULL_R_INCLUDE_DIR libqhull_r/qhull_ra.h REQUIRED)
find_library(QHULL_R_LIBRARY NAMES qhull_r REQUIRED)

# Every .cpp of formats/ and planner/ (the libraries the targets reach).
file(GLOB FORMATS_SOURCES CONFIGURE_DEPENDS ${ROOT}/formats/*.cpp)
file(GLOB PLANNER_SOURCES CONFIGURE_DEPENDS ${ROOT}/planner/*.cpp)
add_library(fuzz_libs STATIC ${FORMATS_SOURCES} ${PLANNER_SOURCES})
target_include_directories(fuzz_libs PUBLIC ${ROOT} ${ROOT}/planner/include)
target_compile_options(fuzz_libs PUBLIC ${SAN} PRIVATE -fsanitize=fuzzer-no-link)
target_link_libraries(fuzz_libs
  PUBLIC Eigen3::Eigen Threads::Threads
  PRIVATE nlohmann_json::nlohmann_json urdfdom::urdfdom_model assimp::assimp ${TINYXML_LIBRARY} ${QHULL_R_LIBRARY})
target_include_directories(fuzz_libs PRIVATE ${QHULL_R_INCLUDE_DIR})
target_link_options(fuzz_libs PUBLIC ${SAN})

foreach(t fuzz_cache fuzz_problem)
  add_executable(${t} ${t}.cpp)
  target_compile_options(${t} PRIVATE -fsanitize=fuzzer)
  target_link_options(${t} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${t} PRIVATE fuzz_libs)
  target_compile_definitions(${t} PRIVATE TEAMGRASP_SOURCE_DIR="${ROOT}")
  set_target_properties(${t} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
endforeach()
