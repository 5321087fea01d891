# A downstream project that asks for the core component only: it must configure without OpenCV,
# nlohmann_json or IPOPT being looked for, compile with none of their headers reachable, and link
# none of their libraries (check_no_heavy_deps.sh reads the binary's dependencies).
cmake_minimum_required(VERSION 3.22)
project(vservo_consumer_core LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(vservo 0.1 REQUIRED COMPONENTS core)
if(TARGET vservo::vision OR TARGET vservo::vservo OR TARGET vservo::planning)
  message(FATAL_ERROR "COMPONENTS core imported more than the core target")
endif()
if(OpenCV_FOUND OR nlohmann_json_FOUND)
  message(FATAL_ERROR "COMPONENTS core looked for OpenCV or nlohmann_json")
endif()
add_executable(consumer_core main.cpp)
target_link_libraries(consumer_core PRIVATE vservo::core)
