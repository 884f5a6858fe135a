cmake_minimum_required(VERSION 3.25)
# Packs the studio into one HTML file (web/CMakeLists.txt): the page with the
# worker's script, the compiled library and the viewer's drawing inlined, and
# the shipped vehicles as JSON. Run as cmake -P with SOURCE_DIR, MODULE_JS,
# VERSION and OUT.
file(READ ${SOURCE_DIR}/web/studio.html page)
file(READ ${SOURCE_DIR}/web/worker.js worker)
file(READ ${MODULE_JS} module)
file(READ ${SOURCE_DIR}/src/trackride/scene_draw.js draw)
set(vehicles "{")
set(sep "")
foreach(v paper m113 m113_fielded m113a)
  file(READ ${SOURCE_DIR}/vehicles/${v}.json text)
  string(APPEND vehicles "${sep}\"${v}.json\": ${text}")
  set(sep ",")
endforeach()
string(APPEND vehicles "}")
foreach(part module worker draw vehicles)
  # Inside a <script> element, "</script" would end it early.
  string(FIND "${${part}}" "</script" at)
  if(NOT at EQUAL -1)
    message(FATAL_ERROR "studio: ${part} holds </script and cannot be inlined")
  endif()
endforeach()
# The worker's script is the compiled module followed by worker.js.
string(REPLACE "@WORKER_JS@" "${module}\n${worker}" page "${page}")
string(REPLACE "@SCENE_DRAW_JS@" "${draw}" page "${page}")
string(REPLACE "@VEHICLES_JSON@" "${vehicles}" page "${page}")
string(REPLACE "@VERSION@" "${VERSION}" page "${page}")
file(WRITE ${OUT}.tmp "${page}")
file(RENAME ${OUT}.tmp ${OUT})
