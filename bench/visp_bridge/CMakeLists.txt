# ViSP 3.5 behind a plain C++ interface (visp_servo.hpp): ViSP's headers are not valid C++20, so
# this small library is compiled as C++17. Used by bench_control and test_visp.
add_library(vservo_visp_bridge STATIC visp_servo.cpp visp_tasks.cpp)
set_target_properties(vservo_visp_bridge PROPERTIES CXX_STANDARD 17 POSITION_INDEPENDENT_CODE ON)
target_include_directories(vservo_visp_bridge PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(vservo_visp_bridge SYSTEM PRIVATE ${VISP_INCLUDE_DIRS})
target_link_libraries(vservo_visp_bridge PRIVATE ${VISP_LIBRARIES})
