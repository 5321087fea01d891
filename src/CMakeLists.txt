configure_file(${PROJECT_SOURCE_DIR}/cmake/version.hpp.in ${PROJECT_BINARY_DIR}/include/vservo/version.hpp @ONLY)

add_library(vservo SHARED
  core/error.cpp
  geometry/se3.cpp
  geometry/camera.cpp
  geometry/pnp.cpp
  control/least_squares.cpp
  control/saturation.cpp
  control/stop_rule.cpp
  control/ibvs.cpp
  control/aibvs.cpp
  features/six_features.cpp
  planning/velocity_profile.cpp
  planning/depth_estimation.cpp
  planning/planner.cpp
  control/leg_edge_ibvs.cpp
  features/cylinder_edge.cpp
  robots/i4r.cpp
  simulation/i4r_sim.cpp
  simulation/i4r_vision.cpp
  vision/render.cpp
  vision/edge_tracker.cpp
  vision/corner_tracker.cpp
  io/scenario_i4r.cpp
  simulation/point_ibvs_sim.cpp
  io/trajectory_log.cpp
  io/atomic_file.cpp
  io/yaml_field.cpp
  io/scenario_common.cpp
  io/scenario_ibvs.cpp
  io/scenario.cpp
)
add_library(vservo::vservo ALIAS vservo)
# Serial arms and the eye-in-hand arm simulation (trajectory-planned IBVS, Keshmiri & Xie).
target_sources(vservo PRIVATE
  robots/serial_arm.cpp
  robots/denso_vs6556g.cpp
  robots/arm_constraints.cpp
  simulation/arm_sim.cpp
  simulation/arm_run_common.cpp
  simulation/arm_ibvs_run.cpp
  simulation/planning_run.cpp
  io/scenario_arm.cpp
  io/planning_tests.cpp
)
# Robustness sweeps (docs/robustness.md): seeded perturbed runs on a thread pool, shards, merge.
find_package(Threads REQUIRED)
target_sources(vservo PRIVATE io/sweep.cpp)
target_link_libraries(vservo PRIVATE Threads::Threads)
set_target_properties(vservo PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
  POSITION_INDEPENDENT_CODE ON)
target_compile_features(vservo PUBLIC cxx_std_20)
target_compile_options(vservo PRIVATE -Wall -Wextra -Wpedantic)
target_include_directories(vservo PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(vservo
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json opencv_core opencv_imgproc
  PRIVATE yaml-cpp opencv_calib3d opencv_imgcodecs PkgConfig::IPOPT)

install(TARGETS vservo EXPORT vservoTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES ${PROJECT_BINARY_DIR}/include/vservo/version.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/vservo)
