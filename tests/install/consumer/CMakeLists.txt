# A program that plans online from a cache through teamgrasp's installed CMake
# package alone (the install test builds it against a fresh prefix).
cmake_minimum_required(VERSION 3.25)
project(teamgrasp_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(teamgrasp 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE teamgrasp::online)
