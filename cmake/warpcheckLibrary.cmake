# warpcheck_library(<name> HEADER_DIR <dir> HEADERS <h...> SOURCES <cpp...>
#                   [PUBLIC <targets...>] [PRIVATE <targets...>])
# One layer library (docs/design.md §1, §9): target warpcheck_<name> with the namespaced alias
# warpcheck::<name>, exported for find_package(warpcheck), its public headers installed under
# include/warpcheck/<dir>/ and included as <warpcheck/<dir>/x.h> both in the tree and installed.
# A header in a room of the layer (HEADERS io/strict_json.h) keeps its room when installed:
# <warpcheck/raytrace/io/strict_json.h>.
function(warpcheck_library name)
  cmake_parse_arguments(PARSE_ARGV 1 arg "" "HEADER_DIR" "HEADERS;SOURCES;PUBLIC;PRIVATE")
  set(target warpcheck_${name})
  add_library(${target} ${arg_SOURCES})
  add_library(warpcheck::${name} ALIAS ${target})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${name} OUTPUT_NAME ${target})
  target_include_directories(${target} PUBLIC
    $<BUILD_INTERFACE:${WARPCHECK_BUILD_INCLUDE_DIR}>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(${target} PUBLIC ${arg_PUBLIC} PRIVATE ${arg_PRIVATE} warpcheck_warnings)
  install(TARGETS ${target} EXPORT warpcheckTargets)
  foreach(header IN LISTS arg_HEADERS)
    cmake_path(GET header PARENT_PATH room)
    install(FILES ${header} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/warpcheck/${arg_HEADER_DIR}/${room})
  endforeach()
endfunction()
