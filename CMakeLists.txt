cmake_minimum_required(VERSION 3.22)
project(vservo VERSION 0.1.0 DESCRIPTION "Vision-based robot control" LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(VSERVO_BUILD_APP "Build the vservo command-line program" ON)
option(VSERVO_BUILD_TESTS "Build the test suite" ON)
option(VSERVO_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(VSERVO_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer (scripts/test-sanitizers.sh)" OFF)
option(VSERVO_FUZZ "Also build the libFuzzer target of the scenario parser (clang; with VSERVO_SANITIZE; scripts/fuzz.sh)" OFF)
option(VSERVO_BUILD_TOOLS "Build the measurement programs in tools/" ON)
option(VSERVO_WITH_VISP "Compare against ViSP in the benchmarks when ViSP is found" ON)
option(VSERVO_WITH_MUJOCO "Build the MuJoCo physics plant of the arm when libmujoco-dev is found" ON)
option(VSERVO_PYTHON "Build the Python bindings (python/, docs/python.md): pybind11, python3-dev, numpy" ON)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d videoio video)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
# URDF arms (io/urdf_arm.hpp): Debian's liburdfdom-dev, linked privately by libvservo.
pkg_check_modules(URDFDOM REQUIRED IMPORTED_TARGET urdfdom)
if(VSERVO_WITH_MUJOCO)
  # The library and its header directly: Debian 12's mujocoConfig.cmake names an include directory
  # of libqhull-dev that libmujoco-dev does not pull in.
  find_library(VSERVO_MUJOCO_LIBRARY mujoco)
  find_path(VSERVO_MUJOCO_INCLUDE_DIR mujoco/mujoco.h)
  if(VSERVO_MUJOCO_LIBRARY AND VSERVO_MUJOCO_INCLUDE_DIR)
    set(mujoco_FOUND TRUE)
    add_library(vservo_mujoco INTERFACE)
    target_include_directories(vservo_mujoco SYSTEM INTERFACE ${VSERVO_MUJOCO_INCLUDE_DIR})
    target_link_libraries(vservo_mujoco INTERFACE ${VSERVO_MUJOCO_LIBRARY})
    message(STATUS "vservo: MuJoCo found (${VSERVO_MUJOCO_LIBRARY}): the arm's physics plant (simulation.plant: mujoco) is built")
  else()
    message(STATUS "vservo: MuJoCo not found: no physics plant (scripts/install-deps.sh installs libmujoco-dev)")
  endif()
endif()

if(VSERVO_SANITIZE)
  # UBSan without its null, alignment and object-size checks: on Eigen-heavy code they nearly
  # double clang's compile time (control/leg_edge_ibvs.cpp at -O1: 28 s with them, 18.5 s without),
  # and each is covered otherwise: a null dereference is a SEGV that ASan reports with its stack,
  # Eigen checks its own alignment (assertions are on in this build), and ASan's bounds checks are
  # stricter than object-size's (docs/robustness.md).
  add_compile_options(-fsanitize=address,undefined -fno-sanitize=null,alignment,object-size
    -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(VSERVO_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang" OR NOT VSERVO_SANITIZE)
    message(FATAL_ERROR "VSERVO_FUZZ needs clang (CXX=clang++) and VSERVO_SANITIZE=ON")
  endif()
endif()

add_subdirectory(src)
if(VSERVO_SANITIZE)
  # A program linking a sanitized libvservo needs the sanitizer runtime (also once installed).
  target_link_options(vservo_core INTERFACE -fsanitize=address,undefined)
endif()
if(VSERVO_FUZZ)
  # libFuzzer's coverage instrumentation where the fuzz target spends its time, the scenario
  # parser (src/io); only tests/fuzz/fuzz_scenario links libFuzzer. Instrumenting the whole
  # library would slow the sanitizer test suite for no gain in the parser's coverage.
  file(GLOB vservo_io_sources ${PROJECT_SOURCE_DIR}/src/io/*.cpp)
  set_source_files_properties(${vservo_io_sources} DIRECTORY ${PROJECT_SOURCE_DIR}/src
    PROPERTIES COMPILE_OPTIONS -fsanitize=fuzzer-no-link)
endif()

# Optional: ViSP 3.5 (Debian libvisp-dev, scripts/install-deps.sh --visp) for the side-by-side
# benchmark and the equivalence test. Never needed to build or use vservo.
if(VSERVO_WITH_VISP AND (VSERVO_BUILD_TESTS OR VSERVO_BUILD_BENCH))
  find_package(VISP QUIET COMPONENTS visp_core visp_visual_features visp_vs visp_robot)
  if(VISP_FOUND)
    message(STATUS "vservo: ViSP ${VISP_VERSION} found: benchmarks and tests compare against it")
    add_subdirectory(bench/visp_bridge)
  else()
    message(STATUS "vservo: ViSP not found: no ViSP comparison (scripts/install-deps.sh --visp adds it)")
  endif()
endif()

if(VSERVO_BUILD_APP)
  add_subdirectory(app)
endif()
if(VSERVO_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(VSERVO_BUILD_BENCH)
  add_subdirectory(bench)
endif()
# Python bindings (python/CMakeLists.txt; off in the sanitizer build: scripts/configure-sanitizers.sh).
if(VSERVO_PYTHON)
  add_subdirectory(python)
endif()
if(VSERVO_BUILD_APP AND VSERVO_BUILD_TOOLS)
  add_subdirectory(tools)
endif()

# Installation: headers, library, CMake package config (find_package(vservo) -> vservo::vservo).
install(DIRECTORY include/vservo DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
configure_package_config_file(cmake/vservoConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/vservoConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/vservo)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/vservoConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/vservoConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/vservoConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/vservo)
