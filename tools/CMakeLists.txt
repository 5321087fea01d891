# Measurement programs whose output the docs quote (not installed).
add_executable(vision_accuracy vision_accuracy/vision_accuracy.cpp)
target_link_libraries(vision_accuracy PRIVATE vservo::vservo)
# Hand-eye calibration's error curves against pose noise (docs/real-images.md).
add_executable(hand_eye_curves hand_eye/hand_eye_curves.cpp)
target_link_libraries(hand_eye_curves PRIVATE vservo::vservo)
