find_package(GTest REQUIRED)
include(GoogleTest)

# vservo_add_test(<name> <sources...> [LABEL <label>]): one GoogleTest executable, its tests
# registered in CTest with the label (default unit).
function(vservo_add_test name)
  cmake_parse_arguments(T "" "LABEL" "" ${ARGN})
  if(NOT T_LABEL)
    set(T_LABEL unit)
  endif()
  add_executable(${name} ${T_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE vservo::vservo GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/src)
  target_compile_definitions(${name} PRIVATE
    VSERVO_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    VSERVO_CLI="$<TARGET_FILE:vservo_cli>")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${T_LABEL})
endfunction()

vservo_add_test(test_geometry test_geometry.cpp)
# No silent wrong answers at the API boundary (sizes, models, cameras).
vservo_add_test(test_api_boundary test_api_boundary.cpp)
vservo_add_test(test_features test_point_feature.cpp)
vservo_add_test(test_control test_least_squares.cpp test_ibvs.cpp)
# The servo loop: simulated time, the wall clock and its watchdog.
vservo_add_test(test_servo_loop test_servo_loop.cpp)
vservo_add_test(test_scenario test_scenario_errors.cpp test_cli.cpp)
# Robustness (docs/robustness.md): the bad-scenario corpus, the command line's bad arguments and
# output folders, faults during a run, SIGINT / SIGTERM.
vservo_add_test(test_robustness test_bad_scenarios.cpp test_run_faults.cpp test_cli_robustness.cpp)
# The scenario parser's fuzz target (libFuzzer with VSERVO_FUZZ) and, in every build, its
# regression inputs replayed (tests/fuzz/).
add_subdirectory(fuzz)
vservo_add_test(test_arm test_arm.cpp test_arm_constraints.cpp test_arm_sim.cpp test_arm_tasks.cpp)
vservo_add_test(test_planning_arm test_planning_arm.cpp)
# The visual predictive controller (planning/predictive.hpp) and its arm runs.
vservo_add_test(test_predictive test_predictive.cpp)
# The MuJoCo plant (skipped when vservo is built without MuJoCo).
vservo_add_test(test_mujoco_arm test_mujoco_arm.cpp)
vservo_add_test(test_i4r test_i4r.cpp)
vservo_add_test(test_vision test_vision.cpp)
vservo_add_test(test_planning test_six_features.cpp test_planning.cpp test_aibvs.cpp)
# Robustness sweeps: perturbations, determinism over threads and shards, merge, the CLI.
vservo_add_test(test_sweep test_sweep.cpp)
# Every shipped scenario against its recorded result (tests/data/shipped_results.json). Not run
# under the sanitizers (label shipped): the same code paths run there in the other tests.
vservo_add_test(test_shipped_scenarios test_shipped_scenarios.cpp LABEL shipped)
# The allocation guard replaces global operator new: keep it in its own executable.
vservo_add_test(test_no_alloc test_no_alloc.cpp alloc_counter.cpp)
# The numerics written out for speed against their Eigen references (docs/performance.md).
vservo_add_test(test_fast_numerics test_fast_numerics.cpp)

# No folder includes one above it; the light layers' headers need neither OpenCV nor JSON.
add_test(NAME layering COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_layers.py ${PROJECT_SOURCE_DIR})
set_tests_properties(layering PROPERTIES LABELS unit)
# The code the docs show (`<!-- excerpt: PATH -->` blocks, docs/tutorial.md) is the examples' code.
add_test(NAME docs_excerpts COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_docs_examples.py ${PROJECT_SOURCE_DIR})
set_tests_properties(docs_excerpts PROPERTIES LABELS unit)
# Every status a function can return is listed at its declaration (tests/check_status_docs.py).
add_test(NAME status_docs COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_status_docs.py ${PROJECT_SOURCE_DIR})
set_tests_properties(status_docs PROPERTIES LABELS unit)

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
vservo_add_test(test_report_cli test_report_cli.cpp test_report_sweep.cpp)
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

# Only with ViSP (scripts/install-deps.sh --visp): the same twist as ViSP, allocation counts.
if(TARGET vservo_visp_bridge)
  vservo_add_test(test_visp test_visp.cpp alloc_counter.cpp)
  target_include_directories(test_visp PRIVATE ${PROJECT_SOURCE_DIR}/bench)
  target_link_libraries(test_visp PRIVATE vservo_visp_bridge)
endif()

# Real cameras and real images (docs/real-images.md): lens distortion in the model, the
# renderer and the loops.
vservo_add_test(test_distortion test_distortion.cpp)
target_link_libraries(test_distortion PRIVATE opencv_calib3d)
# The I4R and planning loops through a distorting lens (12 s; label shipped: not under the
# sanitizers, whose run covers the same distortion code in test_distortion).
vservo_add_test(test_distortion_loops test_distortion_loops.cpp LABEL shipped)
# Camera sources of real images: files, folders, videos, the live camera's refusal.
vservo_add_test(test_image_sources test_image_sources.cpp)
target_link_libraries(test_image_sources PRIVATE opencv_imgcodecs opencv_videoio)
# The trackers on real images (visp-images-data): AprilTag ground truth, the line, the cube's dots
# and corners, every n-th frame.
vservo_add_test(test_real_trackers test_real_trackers.cpp)
target_link_libraries(test_real_trackers PRIVATE opencv_imgcodecs opencv_calib3d)
# Camera calibration on real pattern images and rendered views, its refusals; hand-eye.
vservo_add_test(test_calibration test_calibration.cpp)
target_link_libraries(test_calibration PRIVATE opencv_imgcodecs)
# Bad input for vservo track and vservo calibrate (tests/data/bad_tracking/), the two commands.
vservo_add_test(test_bad_tracking test_bad_tracking.cpp)
target_link_libraries(test_bad_tracking PRIVATE opencv_imgcodecs)
