# The Python module `teamgrasp` (pybind11 from Debian: scripts/install-deps.sh),
# built into build/python and installed beside the interpreter's other modules.
# Debian's interpreter first: the module must import in the python3 that has
# python3-numpy and python3-pytest.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG QUIET)
if(NOT pybind11_FOUND OR NOT Python3_FOUND)
  message(STATUS "teamgrasp: pybind11 or Python 3 not found: the Python module is not built (scripts/install-deps.sh)")
  return()
endif()
set(PYBIND11_PYTHON_VERSION ${Python3_VERSION})
pybind11_add_module(teamgrasp_python NO_EXTRAS teamgrasp_module.cpp)
set_target_properties(teamgrasp_python PROPERTIES OUTPUT_NAME teamgrasp LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
target_link_libraries(teamgrasp_python PRIVATE teamgrasp_online)
# Under the install prefix (never outside it): lib/python3.X/dist-packages,
# which Debian's python3 searches for the default prefix /usr/local.
set(TEAMGRASP_PYTHON_INSTALL_DIR "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages" CACHE STRING
    "Where cmake --install puts the Python module, relative to the prefix")
install(TARGETS teamgrasp_python LIBRARY DESTINATION ${TEAMGRASP_PYTHON_INSTALL_DIR})
set(TEAMGRASP_PYTHON_MODULE_DIR ${CMAKE_BINARY_DIR}/python PARENT_SCOPE)
set(TEAMGRASP_PYTHON ${Python3_EXECUTABLE} PARENT_SCOPE)
