# A downstream project: finds the installed vservo package and uses it.
cmake_minimum_required(VERSION 3.22)
project(vservo_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(vservo 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE vservo::vservo)
