cmake_minimum_required(VERSION 3.25)
project(trackride VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

if(EMSCRIPTEN)
  # The browser's build (make web, web/): the library and the studio alone,
  # single-threaded, without SUNDIALS. Eigen and nlohmann-json are Debian's
  # headers, taken from their own directories so that the host's /usr/include
  # never reaches emscripten's compiler.
  set(TRACKRIDE_SUNDIALS OFF CACHE BOOL "" FORCE)
  add_library(Eigen3::Eigen INTERFACE IMPORTED)
  set_target_properties(Eigen3::Eigen PROPERTIES INTERFACE_INCLUDE_DIRECTORIES /usr/include/eigen3)
  file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/host-headers)
  file(CREATE_LINK /usr/include/nlohmann ${CMAKE_BINARY_DIR}/host-headers/nlohmann SYMBOLIC)
  add_library(nlohmann_json::nlohmann_json INTERFACE IMPORTED)
  set_target_properties(nlohmann_json::nlohmann_json PROPERTIES
                        INTERFACE_INCLUDE_DIRECTORIES ${CMAKE_BINARY_DIR}/host-headers)
  add_library(Threads::Threads INTERFACE IMPORTED)
else()
  find_package(Eigen3 3.3 REQUIRED NO_MODULE)
  find_package(nlohmann_json 3.10 REQUIRED)
  find_package(CLI11 REQUIRED)
  find_package(Threads REQUIRED)
endif()
# Debian's SUNDIALSConfig.cmake drags in MPI, hypre and PETSc; the serial CVODE
# libraries and headers are all trackride needs, so find them directly. Only
# the adams, bdf and erk methods need them (integrator_sundials.cpp): a build
# without SUNDIALS (the browser's, web/) runs dopri alone and refuses the rest.
option(TRACKRIDE_SUNDIALS "use SUNDIALS (the adams, bdf and erk methods)" ON)
if(TRACKRIDE_SUNDIALS)
  find_path(SUNDIALS_INCLUDE_DIR cvode/cvode.h REQUIRED)
  find_library(SUNDIALS_CVODE_LIB sundials_cvode REQUIRED)
  find_library(SUNDIALS_ARKODE_LIB sundials_arkode REQUIRED)
  find_library(SUNDIALS_NVECSERIAL_LIB sundials_nvecserial REQUIRED)
  set(TRACKRIDE_STEPPERS src/trackride/integrator_sundials.cpp)
else()
  set(TRACKRIDE_STEPPERS src/trackride/integrator_no_sundials.cpp)
endif()

# Warnings are the project's own, per target (trackride_warnings), not
# imposed on whoever builds against the installed library.
function(trackride_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
endfunction()
# make sanitize-test: the whole suite under AddressSanitizer and UBSan.
option(TRACKRIDE_SANITIZE "build with -fsanitize=address,undefined" OFF)
if(TRACKRIDE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
# tools/fuzz.sh: libFuzzer targets (clang), the library instrumented for coverage.
option(TRACKRIDE_FUZZ "build the libFuzzer targets (needs clang)" OFF)
if(TRACKRIDE_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

# The animation viewer's page, compiled in so that the tool writes it anywhere;
# its drawing (scene_draw.js) is the studio's too (web/).
file(READ ${CMAKE_SOURCE_DIR}/src/trackride/viewer.html TRACKRIDE_VIEWER_HTML)
file(READ ${CMAKE_SOURCE_DIR}/src/trackride/scene_draw.js TRACKRIDE_SCENE_DRAW_JS)
string(REPLACE "@SCENE_DRAW_JS@" "${TRACKRIDE_SCENE_DRAW_JS}" TRACKRIDE_VIEWER_HTML "${TRACKRIDE_VIEWER_HTML}")
configure_file(src/trackride/viewer_html.hpp.in ${CMAKE_BINARY_DIR}/generated/trackride/viewer_html.hpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS src/trackride/viewer.html src/trackride/scene_draw.js)

add_library(trackride_lib
  src/trackride/road.cpp
  src/trackride/terrain.cpp
  src/trackride/trajectory.cpp
  src/trackride/trajectory_envelope.cpp
  src/trackride/trajectory_exact.cpp
  src/trackride/trajectory_file.cpp
  src/trackride/trajectory_memory.cpp
  src/trackride/contact.cpp
  src/trackride/ground.cpp
  src/trackride/geometry.cpp
  src/trackride/band.cpp
  src/trackride/tension.cpp
  src/trackride/suspension.cpp
  src/trackride/hull.cpp
  src/trackride/dynamics.cpp
  src/trackride/equilibrium.cpp
  src/trackride/impact.cpp
  src/trackride/switching.cpp
  src/trackride/runge_kutta.cpp
  src/trackride/dopri.cpp
  src/trackride/imex.cpp
  src/trackride/integrator.cpp
  ${TRACKRIDE_STEPPERS}
  src/trackride/scenario.cpp
  src/trackride/json_input.cpp
  src/trackride/vehicle_input.cpp
  src/trackride/calibration.cpp
  src/trackride/output.cpp
  src/trackride/run.cpp
  src/trackride/summary_json.cpp
  src/trackride/validation.cpp
  src/trackride/ride.cpp
  src/trackride/mobility.cpp
  src/trackride/mobility_store.cpp
  src/trackride/sweep.cpp
  src/trackride/sweep_table.cpp
  src/trackride/sweep_store.cpp
  src/trackride/scene.cpp
  src/trackride/version.cpp)
# The public headers (installed, reachable from trackride/trackride.hpp) use
# Eigen and the standard library only; nlohmann-json stays inside the library
# and its internal headers (json_input, vehicle_input, scenario_json,
# summary_json), which the CLI, the tests and the fuzzers also include.
target_include_directories(trackride_lib
  PUBLIC $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/src> $<INSTALL_INTERFACE:include>
  PRIVATE ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(trackride_lib
  PUBLIC Eigen3::Eigen Threads::Threads
  PRIVATE $<BUILD_INTERFACE:nlohmann_json::nlohmann_json>)  # header-only: nothing to link
if(TRACKRIDE_SUNDIALS)
  target_include_directories(trackride_lib SYSTEM PRIVATE ${SUNDIALS_INCLUDE_DIR})
  target_link_libraries(trackride_lib PUBLIC ${SUNDIALS_CVODE_LIB} ${SUNDIALS_ARKODE_LIB} ${SUNDIALS_NVECSERIAL_LIB})
endif()
# Position-independent, so that the Python module (a shared object) links it;
# no semantic interposition, so that calls inside it stay direct.
set_target_properties(trackride_lib PROPERTIES OUTPUT_NAME trackride EXPORT_NAME trackride
                                               POSITION_INDEPENDENT_CODE ON)
if(NOT EMSCRIPTEN)
  target_compile_options(trackride_lib PRIVATE -fno-semantic-interposition)
endif()
trackride_warnings(trackride_lib)
target_compile_definitions(trackride_lib PRIVATE TRACKRIDE_VERSION="${PROJECT_VERSION}")
add_library(trackride::trackride ALIAS trackride_lib)
if(EMSCRIPTEN)
  add_subdirectory(web)
  return()
endif()

add_executable(trackride app/main.cpp app/validate.cpp app/sweep.cpp app/ride_metrics.cpp app/mobility.cpp)
target_link_libraries(trackride PRIVATE trackride::trackride nlohmann_json::nlohmann_json CLI11::CLI11)
trackride_warnings(trackride)

# cmake --install: the library, its public headers and the CLI, and a package
# for find_package(trackride) (target trackride::trackride).
include(GNUInstallDirs)
set(TRACKRIDE_PUBLIC_HEADERS
  trackride band calibration contact dynamics equilibrium errors geometry ground impact integrator output road
  mobility ride run scenario scene sweep sweep_store sweep_table switching tension terrain trajectory validation vehicle version)
foreach(h ${TRACKRIDE_PUBLIC_HEADERS})
  install(FILES src/trackride/${h}.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/trackride)
endforeach()
install(TARGETS trackride_lib EXPORT trackrideTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS trackride RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(EXPORT trackrideTargets NAMESPACE trackride:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/trackride)
install(FILES cmake/trackrideConfig.cmake DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/trackride)

# The Python package trackride (python/): pybind11 from Debian, built for
# Debian's /usr/bin/python3 (whose numpy, dask and pytest the tests use)
# into build/python/trackride/. Not in the sanitizer or fuzzing builds: an
# instrumented module would need the sanitizer runtime preloaded into the
# interpreter.
option(TRACKRIDE_PYTHON "build the Python module (pybind11)" ON)
if(TRACKRIDE_SANITIZE OR TRACKRIDE_FUZZ)
  set(TRACKRIDE_PYTHON OFF)
endif()
if(TRACKRIDE_PYTHON)
  if(NOT Python_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
  find_package(pybind11 2.6 CONFIG REQUIRED)
  set(TRACKRIDE_PYTHON_DIR ${CMAKE_BINARY_DIR}/python/trackride)
  pybind11_add_module(trackride_python MODULE python/module.cpp)
  target_link_libraries(trackride_python PRIVATE trackride_lib nlohmann_json::nlohmann_json)
  target_include_directories(trackride_python PRIVATE ${CMAKE_SOURCE_DIR}/app)
  set_target_properties(trackride_python PROPERTIES OUTPUT_NAME _trackride
                        LIBRARY_OUTPUT_DIRECTORY ${TRACKRIDE_PYTHON_DIR})
  trackride_warnings(trackride_python)
  set(TRACKRIDE_PYTHON_SOURCES __init__.py __main__.py _cluster.py _mobility.py)
  foreach(f ${TRACKRIDE_PYTHON_SOURCES})
    configure_file(python/trackride/${f} ${TRACKRIDE_PYTHON_DIR}/${f} COPYONLY)
  endforeach()
  # Installed where the system's Python looks under the prefix: Debian's
  # lib/python3.X/dist-packages (/usr/local by default), else site-packages.
  if(Python_SITEARCH MATCHES "dist-packages")
    set(site dist-packages)
  else()
    set(site site-packages)
  endif()
  set(TRACKRIDE_PYTHON_INSTALL_DIR "lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/${site}"
      CACHE STRING "where cmake --install puts the trackride package, relative to the prefix")
  install(TARGETS trackride_python LIBRARY DESTINATION ${TRACKRIDE_PYTHON_INSTALL_DIR}/trackride)
  foreach(f ${TRACKRIDE_PYTHON_SOURCES})
    install(FILES python/trackride/${f} DESTINATION ${TRACKRIDE_PYTHON_INSTALL_DIR}/trackride)
  endforeach()
endif()

set(TRACKRIDE_FUZZ_TARGETS fuzz_scenario fuzz_vehicle fuzz_overrides fuzz_profile_csv fuzz_run fuzz_sweep_table)
if(TRACKRIDE_FUZZ)
  foreach(target ${TRACKRIDE_FUZZ_TARGETS})
    add_executable(${target} fuzz/${target}.cpp)
    target_link_libraries(${target} PRIVATE trackride_lib nlohmann_json::nlohmann_json)
    target_link_options(${target} PRIVATE -fsanitize=fuzzer)
    target_compile_definitions(${target} PRIVATE TRACKRIDE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  endforeach()
endif()

include(CTest)
if(BUILD_TESTING AND NOT TRACKRIDE_FUZZ)
  # Each fuzz target replayed over its seeds (the shipped files) and over every
  # input that ever made it crash.
  foreach(target ${TRACKRIDE_FUZZ_TARGETS})
    add_executable(${target}_replay fuzz/${target}.cpp fuzz/replay_main.cpp)
    target_link_libraries(${target}_replay PRIVATE trackride_lib nlohmann_json::nlohmann_json)
    trackride_warnings(${target}_replay)
    target_compile_definitions(${target}_replay PRIVATE TRACKRIDE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  endforeach()
  add_test(NAME fuzz_scenario_replay COMMAND fuzz_scenario_replay ${CMAKE_SOURCE_DIR}/scenarios
           ${CMAKE_SOURCE_DIR}/fuzz/regressions/fuzz_scenario)
  add_test(NAME fuzz_vehicle_replay COMMAND fuzz_vehicle_replay ${CMAKE_SOURCE_DIR}/vehicles
           ${CMAKE_SOURCE_DIR}/fuzz/regressions/fuzz_vehicle)
  add_test(NAME fuzz_overrides_replay COMMAND fuzz_overrides_replay ${CMAKE_SOURCE_DIR}/fuzz/seeds/overrides
           ${CMAKE_SOURCE_DIR}/fuzz/regressions/fuzz_overrides)
  add_test(NAME fuzz_profile_csv_replay COMMAND fuzz_profile_csv_replay ${CMAKE_SOURCE_DIR}/scenarios/examples
           ${CMAKE_SOURCE_DIR}/fuzz/regressions/fuzz_profile_csv)
  add_test(NAME fuzz_run_replay COMMAND fuzz_run_replay ${CMAKE_SOURCE_DIR}/fuzz/seeds/run)
  add_test(NAME fuzz_sweep_table_replay COMMAND fuzz_sweep_table_replay ${CMAKE_SOURCE_DIR}/fuzz/seeds/sweep_table
           ${CMAKE_SOURCE_DIR}/fuzz/regressions/fuzz_sweep_table)
  find_package(GTest REQUIRED)
  add_executable(trackride_tests
    src/trackride/road_test.cpp
    src/trackride/terrain_test.cpp
    src/trackride/trajectory_test.cpp
    src/trackride/contact_test.cpp
    src/trackride/ground_test.cpp
    src/trackride/band_test.cpp
    src/trackride/geometry_test.cpp
    src/trackride/dynamics_test.cpp
    src/trackride/scenario_test.cpp
    src/trackride/ride_test.cpp
    src/trackride/sweep_test.cpp
    src/trackride/reliability_test.cpp
    src/trackride/layout_test.cpp
    src/trackride/equilibrium_test.cpp
    src/trackride/switching_test.cpp
    src/trackride/impact_test.cpp
    src/trackride/integrator_test.cpp
    src/trackride/dopri_test.cpp
    src/trackride/imex_test.cpp
    src/trackride/mobility_test.cpp
    src/trackride/suspension_test.cpp
    src/trackride/hull_test.cpp
    src/trackride/calibration_test.cpp
    src/trackride/run_test.cpp
    src/trackride/output_test.cpp)
  target_link_libraries(trackride_tests PRIVATE trackride_lib nlohmann_json::nlohmann_json GTest::gtest_main)
  trackride_warnings(trackride_tests)
  target_compile_definitions(trackride_tests PRIVATE
    TRACKRIDE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  include(GoogleTest)
  gtest_discover_tests(trackride_tests DISCOVERY_TIMEOUT 60)
  add_test(NAME cli_bad_input
    COMMAND bash ${CMAKE_SOURCE_DIR}/tests/cli_bad_input.sh $<TARGET_FILE:trackride> ${CMAKE_SOURCE_DIR})
  add_test(NAME cli_sweep
    COMMAND bash ${CMAKE_SOURCE_DIR}/tests/cli_sweep.sh $<TARGET_FILE:trackride> ${CMAKE_SOURCE_DIR})
  add_test(NAME cli_sweep_shards
    COMMAND bash ${CMAKE_SOURCE_DIR}/tests/cli_shards.sh $<TARGET_FILE:trackride> ${CMAKE_SOURCE_DIR})
  add_test(NAME cli_outputs_belong_together
    COMMAND bash ${CMAKE_SOURCE_DIR}/tests/cli_outputs.sh $<TARGET_FILE:trackride> ${CMAKE_SOURCE_DIR})
  add_test(NAME cli_ride_metrics
    COMMAND bash ${CMAKE_SOURCE_DIR}/tests/cli_ride.sh $<TARGET_FILE:trackride> ${CMAKE_SOURCE_DIR})
  add_test(NAME cli_mobility
    COMMAND bash ${CMAKE_SOURCE_DIR}/tests/cli_mobility.sh $<TARGET_FILE:trackride> ${CMAKE_SOURCE_DIR})
  add_test(NAME cli_mobility_courses
    COMMAND bash ${CMAKE_SOURCE_DIR}/tests/cli_mobility_courses.sh $<TARGET_FILE:trackride> ${CMAKE_SOURCE_DIR})
  add_test(NAME cli_mobility_fleet
    COMMAND bash ${CMAKE_SOURCE_DIR}/tests/cli_mobility_fleet.sh $<TARGET_FILE:trackride> ${CMAKE_SOURCE_DIR})
  add_test(NAME cli_signals_and_limits
    COMMAND bash ${CMAKE_SOURCE_DIR}/tests/cli_signals.sh $<TARGET_FILE:trackride> ${CMAKE_SOURCE_DIR})
  if(TRACKRIDE_SANITIZE)
    set_tests_properties(cli_signals_and_limits PROPERTIES ENVIRONMENT "TRACKRIDE_SANITIZED=1")
  endif()
  add_test(NAME viewer_in_chromium
    COMMAND bash ${CMAKE_SOURCE_DIR}/tests/viewer_test.sh $<TARGET_FILE:trackride> ${CMAKE_SOURCE_DIR})
  # The demo's pipeline end to end (Python's plots, the page). Under the
  # sanitizers it was CI's slowest test (217 s, 140 s of it mobility runs that
  # cli_mobility* make there already, the plots in uninstrumented Python), so
  # the sanitizer build runs only the command no other test there runs whole.
  if(NOT TRACKRIDE_SANITIZE)
    add_test(NAME figures_and_results_page
      COMMAND bash ${CMAKE_SOURCE_DIR}/tests/figures_test.sh $<TARGET_FILE:trackride> ${CMAKE_SOURCE_DIR})
  else()
    add_test(NAME cli_validate
      COMMAND bash ${CMAKE_SOURCE_DIR}/tests/cli_validate.sh $<TARGET_FILE:trackride> ${CMAKE_SOURCE_DIR})
  endif()
  # The installed package: headers free of nlohmann, find_package(trackride)
  # and a program built against trackride::trackride that runs a scenario
  # (packaging, so not repeated in the sanitizer build, whose library needs
  # the sanitizer runtime in every consumer).
  if(NOT TRACKRIDE_SANITIZE)
    add_test(NAME install_and_consume
      COMMAND bash ${CMAKE_SOURCE_DIR}/tests/install_test.sh ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR})
  endif()
  if(TRACKRIDE_PYTHON)
    # pytest from Debian's /usr/bin/python3 on the module just built.
    foreach(suite module cluster mobility)
      add_test(NAME python_${suite}
        COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_SOURCE_DIR}/python/tests/test_${suite}.py)
      set_tests_properties(python_${suite} PROPERTIES ENVIRONMENT
        "PYTHONPATH=${CMAKE_BINARY_DIR}/python;TRACKRIDE_CLI=$<TARGET_FILE:trackride>;TRACKRIDE_SOURCE_DIR=${CMAKE_SOURCE_DIR}")
    endforeach()
    # The longest test (the README's mobility example, two vehicles' default
    # courses, and the CLI's M113 beside it: about 75 s): started first, so
    # that a fresh build's ctest -j2 does not end on it alone.
    set_tests_properties(python_mobility PROPERTIES COST 1000)
  endif()
  add_test(NAME cli_paper_scenarios
    COMMAND bash ${CMAKE_SOURCE_DIR}/tests/cli_scenarios.sh $<TARGET_FILE:trackride> ${CMAKE_SOURCE_DIR})
endif()

find_package(benchmark QUIET)
if(benchmark_FOUND AND NOT TRACKRIDE_FUZZ)
  add_executable(trackride_bench bench/bench_trackride.cpp)
  target_link_libraries(trackride_bench PRIVATE trackride_lib nlohmann_json::nlohmann_json benchmark::benchmark)
  trackride_warnings(trackride_bench)
  target_compile_definitions(trackride_bench PRIVATE TRACKRIDE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
endif()
