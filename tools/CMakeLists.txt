# Measurement programs whose output the docs quote (not installed).
add_executable(vision_accuracy vision_accuracy/vision_accuracy.cpp)
target_link_libraries(vision_accuracy PRIVATE vservo::vservo)
# Hand-eye calibration's error curves against pose noise (docs/real-images.md).
add_executable(hand_eye_curves hand_eye/hand_eye_curves.cpp)
target_link_libraries(hand_eye_curves PRIVATE vservo::vservo)
# vservo's trackers side by side with ViSP 3.5's on visp-images-data (docs/real-images.md); only
# with ViSP (scripts/install-deps.sh --visp). ViSP's headers are C++17: a small bridge library.
if(VSERVO_WITH_VISP)
  find_package(VISP QUIET COMPONENTS visp_core visp_io visp_me visp_blob visp_detection visp_vision)
endif()
if(VSERVO_WITH_VISP AND VISP_FOUND)
  add_library(vservo_visp_trackers STATIC visp_compare/visp_trackers.cpp)
  set_target_properties(vservo_visp_trackers PROPERTIES CXX_STANDARD 17)
  target_include_directories(vservo_visp_trackers SYSTEM PRIVATE ${VISP_INCLUDE_DIRS})
  target_link_libraries(vservo_visp_trackers PRIVATE ${VISP_LIBRARIES})
  add_executable(visp_compare visp_compare/visp_compare.cpp)
  target_link_libraries(visp_compare PRIVATE vservo::vservo vservo_visp_trackers opencv_imgcodecs)
endif()
