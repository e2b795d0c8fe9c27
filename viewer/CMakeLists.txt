# The viewer page of `teamgrasp view` (viewer/README.md). At build time:
#   1. package.json and package-lock.json are copied into ${CMAKE_BINARY_DIR}/viewer
#      and `npm ci` installs the pinned three, esbuild and gltf-validator there
#      (again only when the lock or package.json changes: a stamp file);
#   2. npm's esbuild bundles src/viewer.js with three.js into ONE minified IIFE script;
#   3. template.html and the bundle are built into teamgrasp_viewer (.incbin).
find_program(TEAMGRASP_NPM npm)
find_program(TEAMGRASP_NODE node)
if(NOT TEAMGRASP_NPM OR NOT TEAMGRASP_NODE)
  message(FATAL_ERROR "teamgrasp's viewer page bundles three.js with npm at build time: "
                      "node and npm are missing (bash scripts/install-deps.sh installs them)")
endif()

set(_vdir ${CMAKE_CURRENT_BINARY_DIR})
set(TEAMGRASP_VIEWER_NODE_MODULES ${_vdir}/node_modules CACHE INTERNAL "npm packages of the viewer (gltf-validator for the tests)")
set(_stamp ${_vdir}/node_modules/.teamgrasp-npm-ci.stamp)
set(_bundle ${_vdir}/viewer.bundle.js)

# The bundled three.js version, from the lock (reconfigures when the lock changes).
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json _lock)
string(JSON TEAMGRASP_THREE_VERSION GET "${_lock}" packages node_modules/three version)

add_custom_command(OUTPUT ${_stamp}
  COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/package.json ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json ${_vdir}
  COMMAND ${TEAMGRASP_NPM} ci --no-audit --no-fund --loglevel=error
  COMMAND ${CMAKE_COMMAND} -E touch ${_stamp}
  WORKING_DIRECTORY ${_vdir}
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/package.json ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json
  COMMENT "viewer: npm ci (three ${TEAMGRASP_THREE_VERSION}, esbuild, gltf-validator)"
  VERBATIM)

file(GLOB _sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.js)
add_custom_command(OUTPUT ${_bundle}
  COMMAND ${CMAKE_COMMAND} -E copy_directory ${CMAKE_CURRENT_SOURCE_DIR}/src ${_vdir}/src
  COMMAND ${_vdir}/node_modules/.bin/esbuild src/viewer.js --bundle --minify --format=iife --target=es2022
          --legal-comments=eof --log-level=warning --outfile=${_bundle}
  WORKING_DIRECTORY ${_vdir}
  DEPENDS ${_stamp} ${_sources}
  COMMENT "viewer: esbuild bundles src/viewer.js with three.js"
  VERBATIM)
add_custom_target(teamgrasp_viewer_bundle DEPENDS ${_bundle} ${_stamp})

set(TEAMGRASP_VIEWER_TEMPLATE ${CMAKE_CURRENT_SOURCE_DIR}/template.html)
set(TEAMGRASP_VIEWER_BUNDLE ${_bundle})
configure_file(viewer_assets.cpp.in ${_vdir}/viewer_assets.cpp @ONLY)
set_source_files_properties(${_vdir}/viewer_assets.cpp PROPERTIES
  OBJECT_DEPENDS "${_bundle};${TEAMGRASP_VIEWER_TEMPLATE}")

add_library(teamgrasp_viewer STATIC viewer_page.cpp ${_vdir}/viewer_assets.cpp)
target_include_directories(teamgrasp_viewer PUBLIC ${PROJECT_SOURCE_DIR})
add_dependencies(teamgrasp_viewer teamgrasp_viewer_bundle)
# ccache does not hash the files that .incbin includes: build this target without it.
set_target_properties(teamgrasp_viewer PROPERTIES CXX_COMPILER_LAUNCHER "")
