configure_file(${PROJECT_SOURCE_DIR}/cmake/version.hpp.in ${PROJECT_BINARY_DIR}/include/vservo/version.hpp @ONLY)

# One library, its sources by folder in the order of the data flow (docs/architecture.md): no
# folder includes one below it in this list.
add_library(vservo SHARED
  core/error.cpp
  geometry/se3.cpp
  geometry/camera.cpp
  geometry/pnp.cpp
  features/cylinder_edge.cpp
  features/six_features.cpp
  robots/i4r.cpp
  robots/i4r_rod_image.cpp
  robots/serial_arm.cpp
  robots/denso_vs6556g.cpp
  robots/workspace.cpp
  control/least_squares.cpp
  control/saturation.cpp
  control/stop_rule.cpp
  control/ibvs.cpp
  control/aibvs.cpp
  control/leg_edge_ibvs.cpp
  control/point_controllers.cpp
  control/leg_edge_controller.cpp
  planning/velocity_profile.cpp
  planning/depth_estimation.cpp
  planning/planner.cpp
  planning/arm_constraints.cpp
  planning/plan_player.cpp
  vision/opencv_image.cpp
  vision/image_lens.cpp
  vision/render.cpp
  vision/edge_tracker.cpp
  vision/corner_tracker.cpp
  vision/rod_edge_extractor.cpp
  vision/corner_extractor.cpp
  vision/threaded_camera.cpp
  vision/image_sources.cpp
  vision/calibration.cpp
  vision/trackers.cpp
  vision/apriltag_detector.cpp
  vision/hand_eye.cpp
  loop/servo_loop.cpp
  simulation/free_camera.cpp
  simulation/arm_sim.cpp
  simulation/i4r_robot.cpp
  simulation/point_camera.cpp
  simulation/rod_cameras.cpp
  simulation/target_camera.cpp
  simulation/mujoco_model.cpp
  experiments/trajectory_log.cpp
  experiments/fault_seam.cpp
  experiments/point_ibvs.cpp
  experiments/i4r.cpp
  experiments/arm_common.cpp
  experiments/arm_ibvs.cpp
  experiments/planning.cpp
  experiments/scenario.cpp
  experiments/sweep.cpp
  experiments/planning_tests.cpp
  io/atomic_file.cpp
  io/yaml_field.cpp
  io/scenario_common.cpp
  io/scenario_ibvs.cpp
  io/scenario_i4r.cpp
  io/scenario_arm.cpp
  io/scenario_file.cpp
  io/results.cpp
  io/sweep_files.cpp
  io/camera_files.cpp
  io/tracking_file.cpp
)
add_library(vservo::vservo ALIAS vservo)
# The MuJoCo physics plant of the arm (simulation/mujoco_arm.hpp), when libmujoco-dev is there.
if(VSERVO_WITH_MUJOCO AND mujoco_FOUND)
  target_sources(vservo PRIVATE simulation/mujoco_arm.cpp)
  target_link_libraries(vservo PRIVATE $<BUILD_INTERFACE:vservo_mujoco>)
  target_compile_definitions(vservo PRIVATE VSERVO_HAVE_MUJOCO=1)
endif()
# AprilTag detection (vision/trackers.hpp): Debian's libapriltag-dev, linked privately.
pkg_check_modules(APRILTAG REQUIRED IMPORTED_TARGET apriltag)
target_link_libraries(vservo PRIVATE PkgConfig::APRILTAG)
find_package(Threads REQUIRED)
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
  PRIVATE yaml-cpp opencv_calib3d opencv_imgcodecs opencv_videoio opencv_video PkgConfig::IPOPT)

install(TARGETS vservo EXPORT vservoTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES ${PROJECT_BINARY_DIR}/include/vservo/version.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/vservo)
