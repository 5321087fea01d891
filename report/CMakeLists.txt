# The report's JavaScript bundle: report/src/*.js with three.js and uPlot (npm, pinned in
# package-lock.json), bundled by esbuild into assets/vservo-report.{js,css}. `vservo report`
# inlines both into report.html (app/report_command.cpp). See docs/report.md.
option(VSERVO_BUILD_REPORT "Bundle the report's JavaScript (needs Node.js and npm)" ON)
find_program(VSERVO_NODE node)
find_program(VSERVO_NPM npm)
set(VSERVO_REPORT_ASSETS_DIR ${CMAKE_CURRENT_BINARY_DIR}/assets)
set(VSERVO_REPORT_ASSETS_DIR ${VSERVO_REPORT_ASSETS_DIR} PARENT_SCOPE)
set(VSERVO_REPORT_BUNDLED OFF PARENT_SCOPE)
if(NOT VSERVO_BUILD_REPORT)
  return()
endif()
if(NOT VSERVO_NODE OR NOT VSERVO_NPM)
  message(WARNING "vservo report: node or npm not found: the report bundle is not built and "
                  "`vservo report` will refuse (scripts/install-deps.sh installs them)")
  return()
endif()
set(VSERVO_REPORT_BUNDLED ON PARENT_SCOPE)
file(GLOB report_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*)
set(report_outputs ${VSERVO_REPORT_ASSETS_DIR}/vservo-report.js ${VSERVO_REPORT_ASSETS_DIR}/vservo-report.css)
add_custom_command(OUTPUT ${report_outputs}
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install-node-modules.sh
  COMMAND ${VSERVO_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/bundle.mjs ${VSERVO_REPORT_ASSETS_DIR}
  DEPENDS ${report_sources} ${CMAKE_CURRENT_SOURCE_DIR}/bundle.mjs
          ${CMAKE_CURRENT_SOURCE_DIR}/package.json ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json
  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
  COMMENT "Bundling the report's JavaScript (npm ci when needed, esbuild)"
  VERBATIM)
add_custom_target(vservo_report_bundle ALL DEPENDS ${report_outputs})
install(FILES ${report_outputs} DESTINATION ${CMAKE_INSTALL_DATADIR}/vservo/report)
