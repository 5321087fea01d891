configure_file(${PROJECT_SOURCE_DIR}/cmake/version.hpp.in ${PROJECT_BINARY_DIR}/include/vservo/version.hpp @ONLY)

# Four libraries, one per group of layers (docs/architecture.md, docs/tutorial.md):
#   vservo::core      core, geometry, features, robots, control, the loop: Eigen only (no OpenCV,
#                     no JSON, no YAML): enough for a user's own loop, camera and robot
#   vservo::planning  the IPOPT trajectory planner and its players (+ core)
#   vservo::vision    rendering, trackers, extractors, PnP: OpenCV (+ core)
#   vservo::vservo    simulation, experiments, io: everything the command line uses
# No folder includes one to its right in the list of layers (tests/check_layers.py).
set(vservo_public_includes
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
function(vservo_library name alias)
  add_library(${name} SHARED ${ARGN})
  add_library(vservo::${alias} ALIAS ${name})
  set_target_properties(${name} PROPERTIES VERSION ${PROJECT_VERSION}
    SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR} POSITION_INDEPENDENT_CODE ON EXPORT_NAME ${alias}
    # Installed, each library finds its siblings next to itself (relocatable prefix).
    INSTALL_RPATH "$ORIGIN")
  target_compile_features(${name} PUBLIC cxx_std_20)
  target_compile_options(${name} PRIVATE -Wall -Wextra -Wpedantic)
  target_include_directories(${name} PUBLIC ${vservo_public_includes})
endfunction()

vservo_library(vservo_core core
  core/error.cpp
  core/text.cpp
  geometry/se3.cpp
  geometry/camera.cpp
  geometry/homography.cpp
  features/cylinder_edge.cpp
  features/six_features.cpp
  robots/i4r.cpp
  robots/i4r_rod_image.cpp
  robots/serial_arm.cpp
  robots/denso_vs6556g.cpp
  robots/workspace.cpp
  robots/hexapod.cpp
  control/least_squares.cpp
  control/saturation.cpp
  control/stop_rule.cpp
  control/ibvs.cpp
  control/aibvs.cpp
  control/leg_edge_ibvs.cpp
  control/point_controllers.cpp
  control/task.cpp
  control/pbvs.cpp
  control/two_half_d.cpp
  control/task_controller.cpp
  control/pose_controllers.cpp
  control/leg_edge_controller.cpp
  control/hexapod_leg_ibvs.cpp
  vision/threaded_camera.cpp
  loop/servo_loop.cpp
)
find_package(Threads REQUIRED)
target_link_libraries(vservo_core PUBLIC Eigen3::Eigen Threads::Threads)

vservo_library(vservo_planning planning
  planning/velocity_profile.cpp
  planning/depth_estimation.cpp
  planning/planner.cpp
  planning/arm_constraints.cpp
  planning/plan_player.cpp
  planning/ipopt_common.cpp
  planning/predictive.cpp
)
target_link_libraries(vservo_planning PUBLIC vservo_core PRIVATE PkgConfig::IPOPT)

vservo_library(vservo_vision vision
  vision/opencv_image.cpp
  vision/pnp.cpp
  vision/image_lens.cpp
  vision/render.cpp
  vision/edge_tracker.cpp
  vision/edge_set_tracker.cpp
  vision/corner_tracker.cpp
  vision/rod_edge_extractor.cpp
  vision/hexapod_edge_extractor.cpp
  vision/corner_extractor.cpp
  vision/image_sources.cpp
  vision/calibration.cpp
  vision/trackers.cpp
  vision/apriltag_detector.cpp
  vision/hand_eye.cpp
  vision/image_files.cpp
)
# Real images: the trackers (video: LK), calibration and hand-eye (calib3d), AprilTag (Debian's
# libapriltag-dev), all linked privately. Not the image codecs and video back ends (imgcodecs,
# videoio: about 240 shared libraries, among them libjxl and libhwy, whose load-time code valgrind
# cannot run on every CPU): they are the plugin below, loaded on first use (vision/image_files.hpp).
pkg_check_modules(APRILTAG REQUIRED IMPORTED_TARGET apriltag)
target_link_libraries(vservo_vision PUBLIC vservo_core opencv_core opencv_imgproc
  PRIVATE opencv_calib3d opencv_video PkgConfig::APRILTAG ${CMAKE_DL_LIBS})

# libvservo_image_codecs.so: OpenCV's imgcodecs and videoio behind vision/image_codec_backend.hpp,
# dlopen()ed by libvservo_vision from its own directory the first time an image file or a video is
# read or written. Built and installed with the vision library, next to it.
add_library(vservo_image_codecs MODULE vision/image_codecs_plugin.cpp)
target_compile_features(vservo_image_codecs PRIVATE cxx_std_20)
target_compile_options(vservo_image_codecs PRIVATE -Wall -Wextra -Wpedantic)
target_include_directories(vservo_image_codecs PRIVATE ${PROJECT_SOURCE_DIR}/include ${PROJECT_BINARY_DIR}/include)
target_link_libraries(vservo_image_codecs PRIVATE opencv_core opencv_imgcodecs opencv_videoio)
add_dependencies(vservo_vision vservo_image_codecs)
install(TARGETS vservo_image_codecs LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})

# The kinematic simulators (the free camera, the arm, the I4R, the point camera): Eigen and core
# only, compiled once into libvservo and linked as objects by the core tests that need a plant
# (tests/CMakeLists.txt), which thus load no OpenCV.
add_library(vservo_kinematic_sim OBJECT
  simulation/free_camera.cpp
  simulation/arm_sim.cpp
  simulation/i4r_robot.cpp
  simulation/point_camera.cpp
  simulation/hexapod_robot.cpp)
set_target_properties(vservo_kinematic_sim PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_compile_options(vservo_kinematic_sim PRIVATE -Wall -Wextra -Wpedantic)
target_link_libraries(vservo_kinematic_sim PUBLIC vservo_core)

vservo_library(vservo vservo
  $<TARGET_OBJECTS:vservo_kinematic_sim>
  simulation/rod_cameras.cpp
  simulation/hexapod_images.cpp
  simulation/target_camera.cpp
  simulation/mujoco_model.cpp
  experiments/trajectory_log.cpp
  experiments/fault_seam.cpp
  experiments/point_ibvs.cpp
  experiments/i4r.cpp
  experiments/hexapod.cpp
  experiments/arm_common.cpp
  experiments/arm_check.cpp
  experiments/run_description.cpp
  experiments/arm_ibvs.cpp
  experiments/arm_predictive.cpp
  experiments/planning.cpp
  experiments/scenario.cpp
  experiments/sweep.cpp
  experiments/planning_tests.cpp
  io/atomic_file.cpp
  io/yaml_field.cpp
  io/scenario_common.cpp
  io/scenario_ibvs.cpp
  io/scenario_i4r.cpp
  io/scenario_hexapod.cpp
  io/scenario_arm.cpp
  io/scenario_predictive.cpp
  io/scenario_file.cpp
  io/results.cpp
  io/sweep_files.cpp
  io/camera_files.cpp
  io/tracking_file.cpp
  io/urdf_arm.cpp
)
target_link_libraries(vservo
  PUBLIC vservo_core vservo_planning vservo_vision nlohmann_json::nlohmann_json
  PRIVATE yaml-cpp PkgConfig::URDFDOM)
# The MuJoCo physics plant of the arm (simulation/mujoco_arm.hpp), when libmujoco-dev is there.
if(VSERVO_WITH_MUJOCO AND mujoco_FOUND)
  target_sources(vservo PRIVATE simulation/mujoco_arm.cpp)
  target_link_libraries(vservo PRIVATE $<BUILD_INTERFACE:vservo_mujoco>)
  target_compile_definitions(vservo PRIVATE VSERVO_HAVE_MUJOCO=1)
endif()

foreach(t IN ITEMS core planning vision vservo)
  if(t STREQUAL "vservo")
    set(target vservo)
  else()
    set(target vservo_${t})
  endif()
  install(TARGETS ${target} EXPORT vservo_${t}_targets
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(EXPORT vservo_${t}_targets NAMESPACE vservo:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/vservo)
endforeach()
install(FILES ${PROJECT_BINARY_DIR}/include/vservo/version.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/vservo)
