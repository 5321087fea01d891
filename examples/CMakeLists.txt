# The examples as a user builds them: a separate project that finds an installed vservo.
#
#   cmake --install build --prefix ~/vservo-install        # once, from the vservo tree
#   cmake -S examples -B build-examples -DCMAKE_PREFIX_PATH=~/vservo-install
#   cmake --build build-examples && build-examples/point_ibvs_free_camera
#
# Each example asks only for the components it uses (docs/tutorial.md): core needs Eigen alone,
# planning adds the IPOPT-based planner (linked privately, so no IPOPT headers here), vservo (the
# whole library: simulators, experiments, files) adds OpenCV and nlohmann_json.
cmake_minimum_required(VERSION 3.22)
project(vservo_examples LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(vservo 0.1 REQUIRED COMPONENTS core planning vservo)

foreach(example point_ibvs_free_camera denso_arm own_robot)
  add_executable(${example} ${example}.cpp)
  target_link_libraries(${example} PRIVATE vservo::core)
endforeach()
add_executable(planner planner.cpp)
target_link_libraries(planner PRIVATE vservo::planning)
add_executable(i4r_model i4r_model.cpp)  # the I4R simulator and its camera live in vservo::vservo
target_link_libraries(i4r_model PRIVATE vservo::vservo)
