# warpcheck::report — result files (results.json, frames.csv, table3.csv) and the report a person
# reads (HTML, Markdown, SVG plots, PNG images), over the engine's results.
set(WARPCHECK_REPORT_HEADERS
  report.h report_images.h report_results.h report_svg.h results_writer.h table3_columns.h)
add_library(warpcheck_report
  report.cpp report_charts.cpp report_html.cpp report_images.cpp report_markdown.cpp
  report_results.cpp report_svg.cpp results_writer.cpp table3_columns.cpp)
add_library(warpcheck::report ALIAS warpcheck_report)
set_target_properties(warpcheck_report PROPERTIES EXPORT_NAME report OUTPUT_NAME warpcheck_report)
target_include_directories(warpcheck_report PUBLIC
  $<BUILD_INTERFACE:${WARPCHECK_BUILD_INCLUDE_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(warpcheck_report
  PUBLIC warpcheck::validate
  PRIVATE OpenImageIO::OpenImageIO warpcheck_warnings)
install(TARGETS warpcheck_report EXPORT warpcheckTargets)
install(FILES ${WARPCHECK_REPORT_HEADERS}
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/warpcheck/validate/report)
