find_package(GTest REQUIRED)
include(GoogleTest)

# vservo_add_test(<name> <sources...> [LABEL <label>] [LINK <targets...>]): one GoogleTest
# executable linking only what it tests (LINK, default vservo::vservo), its tests registered in
# CTest with the label (default unit). The tests of vservo::core link vservo::core alone: they
# load no OpenCV and no image codec (CTest test_links, tests/check_test_links.py).
#
# Which builds build a test (SETS, default sanitizers): scripts/test.sh runs each test in the build
# that checks it best, the core tests in both (docs/robustness.md, "What CI runs"):
#   release     the Release build users get: allocation counts, shipped results, the report's
#               tests, the package, and the core tests (valgrind memcheck runs them)
#   sanitizers  the ASan + UBSan build: every unit test of the numerical, vision, loop and parser code
#   memcheck    (with sanitizers) also built, not run, by the Release build: valgrind memcheck runs
#               it there (tests/memcheck_tests.txt)
# VSERVO_TESTS (all, release, sanitizers) chooses; a developer's single build (all) has every test.
set(VSERVO_TESTS "all" CACHE STRING "Which tests to build: all, release or sanitizers (tests/CMakeLists.txt)")
set_property(CACHE VSERVO_TESTS PROPERTY STRINGS all release sanitizers)
if(NOT VSERVO_TESTS MATCHES "^(all|release|sanitizers)$")
  message(FATAL_ERROR "VSERVO_TESTS must be all, release or sanitizers, not '${VSERVO_TESTS}'")
endif()
# How CTest runs a test program's GoogleTest cases (VSERVO_TEST_SHARDS):
#   0   each case is its own CTest test (gtest_discover_tests): a developer's view, one line per case.
#   N   each program is N CTest tests <program>.shard<k>of<N>, each running every N-th case in one
#       process (GoogleTest's sharding: GTEST_TOTAL_SHARDS, GTEST_SHARD_INDEX). The sanitizer build
#       (scripts/configure-sanitizers.sh) uses it: an ASan + UBSan program takes about 0.2 s of CPU
#       to start, which one process per case paid over a thousand times (docs/robustness.md).
set(VSERVO_TEST_SHARDS "0" CACHE STRING "0: one CTest test per GoogleTest case; N > 0: N shards per test program")
if(NOT VSERVO_TEST_SHARDS MATCHES "^[0-9]+$")
  message(FATAL_ERROR "VSERVO_TEST_SHARDS must be a whole number (0: one CTest test per case), not '${VSERVO_TEST_SHARDS}'")
endif()
function(vservo_add_test name)
  cmake_parse_arguments(T "" "LABEL" "LINK;SETS" ${ARGN})
  if(NOT T_SETS)
    set(T_SETS sanitizers)
  endif()
  # memcheck: also built in the Release build for scripts/test-memcheck.sh, but registered in CTest
  # only by the sanitizer build, where it runs under ASan + UBSan.
  set(register ON)
  if(VSERVO_TESTS STREQUAL "release" AND "memcheck" IN_LIST T_SETS AND NOT "release" IN_LIST T_SETS)
    set(register OFF)
  elseif(NOT VSERVO_TESTS STREQUAL "all" AND NOT VSERVO_TESTS IN_LIST T_SETS)
    return()
  endif()
  if(NOT T_LABEL)
    set(T_LABEL unit)
  endif()
  if(NOT T_LINK)
    set(T_LINK vservo::vservo)
  endif()
  add_executable(${name} ${T_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE ${T_LINK} GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/src)
  target_compile_definitions(${name} PRIVATE
    VSERVO_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    VSERVO_CLI="$<TARGET_FILE:vservo_cli>")
  if(register AND VSERVO_TEST_SHARDS GREATER 0)
    math(EXPR last "${VSERVO_TEST_SHARDS} - 1")
    foreach(k RANGE 0 ${last})
      math(EXPR shown "${k} + 1")
      set(shard ${name}.shard${shown}of${VSERVO_TEST_SHARDS})
      add_test(NAME ${shard} COMMAND ${name})
      set_tests_properties(${shard} PROPERTIES LABELS ${T_LABEL}
        ENVIRONMENT "GTEST_TOTAL_SHARDS=${VSERVO_TEST_SHARDS};GTEST_SHARD_INDEX=${k}")
    endforeach()
  elseif(register)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${T_LABEL})
  endif()
endfunction()

# The tests of vservo::core (geometry, features, robots, control, the loop): core alone, plus the
# kinematic simulators (src/simulation, Eigen only) where a test needs a plant.
# The shared vocabulary (core/): formatting, text, files, commands, statuses, images, measurements.
vservo_add_test(test_core test_core.cpp LINK vservo::core SETS release sanitizers)
vservo_add_test(test_geometry test_geometry.cpp LINK vservo::core SETS release sanitizers)
vservo_add_test(test_features test_point_feature.cpp LINK vservo::core SETS release sanitizers)
vservo_add_test(test_robots test_arm.cpp LINK vservo::core SETS release sanitizers)
# General chains and URDF arms (io/urdf_arm.hpp): the DENSO as a URDF against its DH model, FD
# checks, numerical IK, the bad-URDF corpus (tests/data/bad_urdf/).
vservo_add_test(test_urdf_arm test_urdf_arm.cpp SETS release sanitizers)
vservo_add_test(test_control test_least_squares.cpp test_ibvs.cpp test_tasks.cpp LINK vservo::core SETS release sanitizers)
# The servo loop: simulated time, the wall clock and its watchdog.
vservo_add_test(test_loop test_servo_loop.cpp test_task_loops.cpp test_timing_stats.cpp LINK vservo::core vservo_kinematic_sim SETS release sanitizers)
# No silent wrong answers at the API boundary (sizes, models, cameras).
vservo_add_test(test_api_boundary test_api_boundary.cpp)
# Point IBVS runs of the free camera (experiments/point_ibvs.hpp).
vservo_add_test(test_experiments test_point_ibvs_runs.cpp test_hexapod_runs.cpp)
vservo_add_test(test_scenario test_scenario_errors.cpp test_cli.cpp test_atomic_file.cpp test_free_camera_laws.cpp)
# Robustness (docs/robustness.md): the bad-scenario corpus, the command line's bad arguments and
# output folders, faults during a run, SIGINT / SIGTERM.
vservo_add_test(test_robustness test_bad_scenarios.cpp test_run_faults.cpp test_cli_robustness.cpp)
# The scenario parser's fuzz target (libFuzzer with VSERVO_FUZZ) and, in every build, its
# regression inputs replayed (tests/fuzz/).
if(NOT VSERVO_TESTS STREQUAL "release")
  add_subdirectory(fuzz)
endif()
vservo_add_test(test_arm test_arm_constraints.cpp test_arm_sim.cpp test_arm_tasks.cpp SETS sanitizers memcheck)
vservo_add_test(test_planning_arm test_planning_arm.cpp)
# The visual predictive controller (planning/predictive.hpp) and its arm runs.
vservo_add_test(test_predictive test_predictive.cpp)
# The MuJoCo plant (skipped when vservo is built without MuJoCo).
vservo_add_test(test_mujoco_arm test_mujoco_arm.cpp SETS sanitizers memcheck)
vservo_add_test(test_i4r test_i4r.cpp SETS sanitizers memcheck)
vservo_add_test(test_vision test_vision.cpp test_pnp.cpp test_hexapod_images.cpp test_corner_extractor.cpp)
vservo_add_test(test_planning test_six_features.cpp test_planning.cpp test_aibvs.cpp test_plan_player.cpp SETS sanitizers memcheck)
# Robustness sweeps: perturbations, determinism over threads and shards, merge, the CLI.
vservo_add_test(test_sweep test_sweep.cpp)
# Every shipped scenario against its recorded result (tests/data/shipped_results.json). Not run
# under the sanitizers (label shipped): the same code paths run there in the other tests.
vservo_add_test(test_shipped_scenarios test_shipped_scenarios.cpp LABEL shipped SETS release)
# The allocation guard replaces global operator new: keep it in its own executable.
vservo_add_test(test_no_alloc test_no_alloc.cpp alloc_counter.cpp SETS release)
# The numerics written out for speed against their Eigen references (docs/performance.md).
vservo_add_test(test_fast_numerics test_fast_numerics.cpp LINK vservo::core vservo_kinematic_sim SETS release sanitizers)
# The Gough-Stewart hexapod: model, kinematics, vision-based models, the leg-observation law, loop runs.
vservo_add_test(test_hexapod test_hexapod.cpp LINK vservo::core vservo_kinematic_sim SETS release sanitizers)

# No folder includes one above it; the light layers' headers need neither OpenCV nor JSON.
add_test(NAME layering COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_layers.py ${PROJECT_SOURCE_DIR})
set_tests_properties(layering PROPERTIES LABELS unit)
# Each test program links only what it tests: the core tests load no OpenCV, no program but the
# image-file tests loads an image codec, memcheck's programs none (tests/check_test_links.py).
add_test(NAME test_links COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_test_links.py ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
set_tests_properties(test_links PROPERTIES LABELS unit)
# The checks of the sources, the package, the figures and the report run in the Release build.
if(NOT VSERVO_TESTS STREQUAL "sanitizers")
# The code the docs show (`<!-- excerpt: PATH -->` blocks, docs/tutorial.md) is the examples' code.
add_test(NAME docs_excerpts COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_docs_examples.py ${PROJECT_SOURCE_DIR})
set_tests_properties(docs_excerpts PROPERTIES LABELS unit)
# Every status a function can return is listed at its declaration (tests/check_status_docs.py).
add_test(NAME status_docs COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_status_docs.py ${PROJECT_SOURCE_DIR})
set_tests_properties(status_docs PROPERTIES LABELS unit)
# Every public header is included by a test (tests/check_headers.py).
add_test(NAME headers_tested COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_headers.py ${PROJECT_SOURCE_DIR})
set_tests_properties(headers_tested PROPERTIES LABELS unit)
# pi, the degree factors, NaN and infinity come from vservo/core/units.hpp only (tests/check_units.py).
add_test(NAME units_constants COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_units.py ${PROJECT_SOURCE_DIR})
set_tests_properties(units_constants PROPERTIES LABELS unit)

# Downstream projects against the installed package (tests/consumer/run_consumer_test.cmake): one
# linking everything (vservo::vservo), one asking for the core component only (no OpenCV, JSON or
# IPOPT header reachable, no such library loaded), and the examples of docs/tutorial.md
# (examples/CMakeLists.txt), each of which must run to success.
set(consumer_projects
  "full=${CMAKE_CURRENT_SOURCE_DIR}/consumer=consumer"
  "core=${CMAKE_CURRENT_SOURCE_DIR}/consumer_core=check_no_heavy_deps.sh"
  "examples=${PROJECT_SOURCE_DIR}/examples=point_ibvs_free_camera:denso_arm:i4r_model:own_robot:planner")
string(REPLACE ";" "," consumer_projects "${consumer_projects}")
add_test(NAME consumer_find_package
  COMMAND ${CMAKE_COMMAND}
    -DVSERVO_BUILD_DIR=${PROJECT_BINARY_DIR}
    "-DPROJECTS=${consumer_projects}"
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer_work
    -DGENERATOR=${CMAKE_GENERATOR}
    -DCXX_COMPILER=${CMAKE_CXX_COMPILER}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer_test.cmake)
set_tests_properties(consumer_find_package PROPERTIES LABELS integration TIMEOUT 600)

# The figures and the report (docs/report.md): the plotting module on real runs, `vservo report`
# bad input and output, the report's JavaScript geometry against the simulators, and the browser
# test (headless Chromium through playwright-core; report/test/run-browser-test.sh).
if(VSERVO_NODE)
  set(vservo_node ${VSERVO_NODE})
else()
  set(vservo_node node)
endif()
add_test(NAME plots_module COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_plots.py)
add_test(NAME report_js_geometry COMMAND ${vservo_node} --test ${PROJECT_SOURCE_DIR}/report/test/kinematics.test.mjs)
add_test(NAME report_js_plots COMMAND ${vservo_node} --test ${PROJECT_SOURCE_DIR}/report/test/plots.test.mjs)
add_test(NAME report_browser
  COMMAND bash ${PROJECT_SOURCE_DIR}/report/test/run-browser-test.sh $<TARGET_FILE:vservo_cli>)
set_tests_properties(plots_module report_js_geometry report_js_plots report_browser PROPERTIES
  LABELS integration TIMEOUT 300 ENVIRONMENT "VSERVO_CLI=$<TARGET_FILE:vservo_cli>")

# Sweeps on cluster engines for real (tests/cluster/, docs/robustness.md): the GNU parallel
# recipe on this machine (seconds: in CI, not under the sanitizers, label cluster); the Slurm
# recipe on a one-node cluster the script starts as root (about 30 s, daemons and ports: only
# with -DVSERVO_TEST_SLURM=ON or scripts/test-cluster.sh).
find_program(VSERVO_GNU_PARALLEL parallel)
if(VSERVO_GNU_PARALLEL)
  add_test(NAME cluster_parallel_sweep
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cluster/parallel_sweep.sh $<TARGET_FILE:vservo_cli> 2)
  set_tests_properties(cluster_parallel_sweep PROPERTIES LABELS cluster TIMEOUT 300 RUN_SERIAL TRUE)
endif()
option(VSERVO_TEST_SLURM "Also run the Slurm sweep test (starts munged, slurmctld and slurmd as root)" OFF)
if(VSERVO_TEST_SLURM)
  add_test(NAME cluster_slurm_sweep
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cluster/slurm_sweep.sh $<TARGET_FILE:vservo_cli>)
  set_tests_properties(cluster_slurm_sweep PROPERTIES LABELS cluster TIMEOUT 900 RUN_SERIAL TRUE)
endif()
endif()

# `vservo report` and the sweep pages, through the command line.
vservo_add_test(test_report_cli test_report_cli.cpp test_report_sweep.cpp SETS release)

# Only with ViSP (scripts/install-deps.sh --visp): the same twist as ViSP, allocation counts.
if(TARGET vservo_visp_bridge AND NOT VSERVO_TESTS STREQUAL "sanitizers")
  vservo_add_test(test_visp test_visp.cpp test_visp_tasks.cpp alloc_counter.cpp SETS release)
  target_include_directories(test_visp PRIVATE ${PROJECT_SOURCE_DIR}/bench)
  target_link_libraries(test_visp PRIVATE vservo_visp_bridge)
endif()

# Real cameras and real images (docs/real-images.md): lens distortion in the model, the
# renderer and the loops.
vservo_add_test(test_distortion test_distortion.cpp)
if(TARGET test_distortion)
  target_link_libraries(test_distortion PRIVATE opencv_calib3d)
endif()
# The I4R and planning loops through a distorting lens (12 s; label shipped: not under the
# sanitizers, whose run covers the same distortion code in test_distortion).
vservo_add_test(test_distortion_loops test_distortion_loops.cpp LABEL shipped SETS release)
# Camera sources of real images: files, folders, videos, the live camera's refusal.
vservo_add_test(test_image_sources test_image_sources.cpp test_image_files.cpp)
if(TARGET test_image_sources)
  target_link_libraries(test_image_sources PRIVATE opencv_imgcodecs opencv_videoio)
endif()
# The trackers on real images (visp-images-data): AprilTag ground truth, the line, the cube's dots
# and corners, every n-th frame.
vservo_add_test(test_real_trackers test_real_trackers.cpp)
if(TARGET test_real_trackers)
  target_link_libraries(test_real_trackers PRIVATE opencv_imgcodecs opencv_calib3d)
endif()
# Camera calibration on real pattern images and rendered views, its refusals; hand-eye.
vservo_add_test(test_calibration test_calibration.cpp)
if(TARGET test_calibration)
  target_link_libraries(test_calibration PRIVATE opencv_imgcodecs)
endif()
# Bad input for vservo track and vservo calibrate (tests/data/bad_tracking/), the two commands.
vservo_add_test(test_bad_tracking test_bad_tracking.cpp)
if(TARGET test_bad_tracking)
  target_link_libraries(test_bad_tracking PRIVATE opencv_imgcodecs)
endif()
