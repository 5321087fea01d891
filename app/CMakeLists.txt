find_package(CLI11 REQUIRED)
add_executable(vservo_cli main.cpp run_command.cpp check_command.cpp report_command.cpp report_sweep.cpp rebuild_command.cpp
  sweep_command.cpp calibrate_command.cpp track_command.cpp)
set_target_properties(vservo_cli PROPERTIES OUTPUT_NAME vservo)
target_compile_options(vservo_cli PRIVATE -Wall -Wextra -Wpedantic)
target_link_libraries(vservo_cli PRIVATE vservo::vservo CLI11::CLI11)
# Find libvservo next to the binary (build tree) or in ../lib (installed).
set_target_properties(vservo_cli PROPERTIES INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
install(TARGETS vservo_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# The report's JavaScript bundle (report/, docs/report.md): `vservo report` inlines it.
add_subdirectory(${PROJECT_SOURCE_DIR}/report ${PROJECT_BINARY_DIR}/report)
target_compile_definitions(vservo_cli PRIVATE VSERVO_REPORT_ASSETS_BUILD_DIR="${VSERVO_REPORT_ASSETS_DIR}")
