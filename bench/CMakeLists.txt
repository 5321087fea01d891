find_package(benchmark REQUIRED)

# vservo_add_bench(<name> <sources...>): one Google Benchmark program.
function(vservo_add_bench name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE vservo::vservo benchmark::benchmark)
endfunction()

vservo_add_bench(bench_planning bench_planning.cpp)
vservo_add_bench(bench_vision bench_vision.cpp)
vservo_add_bench(bench_control bench_control.cpp)
# The stacked task, PBVS and 2 1/2 D steps (docs/tasks.md).
vservo_add_bench(bench_laws bench_laws.cpp)
vservo_add_bench(bench_loop bench_loop.cpp)
target_compile_definitions(bench_loop PRIVATE VSERVO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Side by side with ViSP (optional, see the root CMakeLists.txt and docs/performance.md).
if(TARGET vservo_visp_bridge)
  target_compile_definitions(bench_control PRIVATE VSERVO_HAVE_VISP=1)
  target_link_libraries(bench_control PRIVATE vservo_visp_bridge)
endif()
# General chains from URDF (the Panda, the UR5e) beside Orocos KDL when it is installed
# (liborocos-kdl-dev: a comparison only, vservo does not link it; docs/arms.md).
vservo_add_bench(bench_arms bench_arms.cpp)
target_compile_definitions(bench_arms PRIVATE VSERVO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
find_package(orocos_kdl QUIET)
if(orocos_kdl_FOUND)
  target_compile_definitions(bench_arms PRIVATE VSERVO_HAVE_KDL=1)
  target_include_directories(bench_arms SYSTEM PRIVATE ${orocos_kdl_INCLUDE_DIRS})
  target_link_libraries(bench_arms PRIVATE ${orocos_kdl_LIBRARIES})
endif()
vservo_add_bench(bench_planner_tests bench_planner_tests.cpp)
target_compile_definitions(bench_planner_tests PRIVATE VSERVO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# The visual predictive controller's solves on the four tests (docs/predictive.md).
vservo_add_bench(bench_predictive bench_predictive.cpp)
target_compile_definitions(bench_predictive PRIVATE VSERVO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# The I4R sweep's runs per second (docs/performance.md).
vservo_add_bench(bench_sweep bench_sweep.cpp)
target_compile_definitions(bench_sweep PRIVATE VSERVO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
