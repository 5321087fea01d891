# Measurement programs whose output the docs quote (not installed).
add_executable(vision_accuracy vision_accuracy/vision_accuracy.cpp)
target_link_libraries(vision_accuracy PRIVATE vservo::vservo)
