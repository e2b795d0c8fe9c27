# The install test: `cmake --install` of the build into a fresh prefix, then
# the consumer project (tests/install/consumer) configured with only that
# prefix on CMAKE_PREFIX_PATH, built, and run on the chair's coarse cache; its
# optimum must equal `teamgrasp plan --algorithm exact`'s.
# Variables: BUILD (the build folder), SRC (the source tree), WORK (scratch).
file(REMOVE_RECURSE ${WORK})
file(MAKE_DIRECTORY ${WORK})
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
  set(OUT "${out}" PARENT_SCOPE)
endfunction()
run(${CMAKE_COMMAND} --install ${BUILD} --prefix ${WORK}/prefix)
foreach(f bin/teamgrasp bin/teamgrasp-offline include/teamgrasp/planner.hpp include/teamgrasp/formats/plan.hpp
          lib/cmake/teamgrasp/teamgraspConfig.cmake lib/cmake/teamgrasp/teamgraspConfigVersion.cmake)
  if(NOT EXISTS ${WORK}/prefix/${f})
    message(FATAL_ERROR "not installed: ${f}")
  endif()
endforeach()
# The internals are not installed.
foreach(f include/teamgrasp/planner/csp.hpp include/teamgrasp/formats/cache.hpp include/teamgrasp/formats/huge_pages.hpp)
  if(EXISTS ${WORK}/prefix/${f})
    message(FATAL_ERROR "an internal header is installed: ${f}")
  endif()
endforeach()
run(${CMAKE_COMMAND} -S ${SRC}/tests/install/consumer -B ${WORK}/consumer -DCMAKE_BUILD_TYPE=Release
    -DCMAKE_PREFIX_PATH=${WORK}/prefix)
run(${CMAKE_COMMAND} --build ${WORK}/consumer)
# The installed tool makes the cache (and so is checked too).
run(${WORK}/prefix/bin/teamgrasp precompute ${SRC}/examples/chair/problem.json --resolution coarse --seed 1
    --threads 2 -o ${WORK}/chair.tgc)
run(${WORK}/consumer/consumer ${WORK}/chair.tgc)
set(consumer_out "${OUT}")
if(NOT consumer_out MATCHES "optimum ([0-9]+) regrasps")
  message(FATAL_ERROR "consumer printed: ${consumer_out}")
endif()
set(theirs ${CMAKE_MATCH_1})
run(${WORK}/prefix/bin/teamgrasp plan ${WORK}/chair.tgc -o ${WORK}/plan.json --algorithm exact)
if(NOT OUT MATCHES "regrasps   ([0-9]+)")
  message(FATAL_ERROR "teamgrasp plan printed: ${OUT}")
endif()
if(NOT theirs EQUAL CMAKE_MATCH_1)
  message(FATAL_ERROR "the consumer's optimum (${theirs}) differs from teamgrasp plan's (${CMAKE_MATCH_1})")
endif()
# A version the package does not promise is refused.
file(WRITE ${WORK}/v9/CMakeLists.txt "cmake_minimum_required(VERSION 3.25)\nproject(v9 LANGUAGES CXX)\nfind_package(teamgrasp 9.0 REQUIRED)\n")
execute_process(COMMAND ${CMAKE_COMMAND} -S ${WORK}/v9 -B ${WORK}/v9/build -DCMAKE_PREFIX_PATH=${WORK}/prefix
                RESULT_VARIABLE rc OUTPUT_QUIET ERROR_QUIET)
if(rc EQUAL 0)
  message(FATAL_ERROR "find_package(teamgrasp 9.0) succeeded against version 0.1")
endif()
message(STATUS "installed package: ${consumer_out}")
file(REMOVE_RECURSE ${WORK})
