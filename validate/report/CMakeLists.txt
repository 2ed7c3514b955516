# warpcheck::report — result files (results.json, frames.csv, table3.csv) and the report a person
# reads (HTML, Markdown, SVG plots, PNG images), over the engine's results.
warpcheck_library(report HEADER_DIR validate/report
  HEADERS
    csv_text.h report.h report_images.h report_results.h report_svg.h results_writer.h
    sweep_report.h table3_columns.h validation_report.h validation_writer.h
  SOURCES
    csv_text.cpp report.cpp report_charts.cpp report_html.cpp report_images.cpp report_markdown.cpp
    report_results.cpp report_svg.cpp results_writer.cpp sweep_report.cpp table3_columns.cpp
    validation_report.cpp validation_writer.cpp
  PUBLIC warpcheck::validate
  PRIVATE OpenImageIO::OpenImageIO)
