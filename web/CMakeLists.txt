# trackride studio (make web): the library compiled to WebAssembly by Debian's
# emscripten, behind the thin binding studio.cpp, and packed with the page
# (studio.html), its Web Worker (worker.js) and the viewer's drawing
# (src/trackride/scene_draw.js) into one file, build-web/studio/index.html,
# that opens from disk (file://) as well as from a server.
set_target_properties(trackride_lib PROPERTIES POSITION_INDEPENDENT_CODE OFF)
# WebAssembly's own exceptions (the library throws InputError, SolverError):
# zero cost until one is thrown, unlike emscripten's JavaScript emulation.
target_compile_options(trackride_lib PRIVATE -fwasm-exceptions)
add_executable(trackride_studio studio.cpp)
target_link_libraries(trackride_studio PRIVATE trackride_lib nlohmann_json::nlohmann_json)
target_compile_options(trackride_studio PRIVATE -fwasm-exceptions)
trackride_warnings(trackride_studio)
# One JavaScript file with the WebAssembly inside (SINGLE_FILE): nothing for
# file:// to block. A factory (MODULARIZE) the worker calls; the file system
# (FS) for what the user drops on the page.
target_link_options(trackride_studio PRIVATE
  -fwasm-exceptions -lembind -sMODULARIZE=1 -sEXPORT_NAME=createTrackride -sSINGLE_FILE=1
  -sALLOW_MEMORY_GROWTH=1 -sINITIAL_MEMORY=64MB -sENVIRONMENT=worker,node -sEXPORTED_RUNTIME_METHODS=FS)
set_target_properties(trackride_studio PROPERTIES SUFFIX .js)

set(STUDIO_PAGE ${CMAKE_BINARY_DIR}/studio/index.html)
set(STUDIO_PARTS ${CMAKE_CURRENT_SOURCE_DIR}/studio.html ${CMAKE_CURRENT_SOURCE_DIR}/worker.js
    ${CMAKE_SOURCE_DIR}/src/trackride/scene_draw.js ${CMAKE_SOURCE_DIR}/vehicles/paper.json
    ${CMAKE_SOURCE_DIR}/vehicles/m113.json ${CMAKE_SOURCE_DIR}/vehicles/m113_fielded.json
    ${CMAKE_SOURCE_DIR}/vehicles/m113a.json)
add_custom_command(OUTPUT ${STUDIO_PAGE}
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -DMODULE_JS=$<TARGET_FILE:trackride_studio>
          -DVERSION=${PROJECT_VERSION} -DOUT=${STUDIO_PAGE} -P ${CMAKE_CURRENT_SOURCE_DIR}/pack.cmake
  DEPENDS trackride_studio ${STUDIO_PARTS} ${CMAKE_CURRENT_SOURCE_DIR}/pack.cmake
  COMMENT "packing the studio into ${STUDIO_PAGE}")
add_custom_target(studio ALL DEPENDS ${STUDIO_PAGE})
