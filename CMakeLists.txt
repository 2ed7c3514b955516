cmake_minimum_required(VERSION 3.25)
project(warpcheck VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

option(WARPCHECK_BUILD_TESTS "Build the test suite" ON)
option(WARPCHECK_BUILD_BENCH "Build the Google Benchmark binaries" ON)
option(WARPCHECK_BUILD_FUZZ "Build libFuzzer targets (clang only)" OFF)
option(WARPCHECK_BUILD_PYTHON "Build the Python package (import warpcheck) when pybind11 is found" ON)
option(WARPCHECK_USE_CCACHE "Compile through ccache when it is installed (fast rebuilds and CI)" ON)
if(WARPCHECK_USE_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  find_program(WARPCHECK_CCACHE ccache)
  if(WARPCHECK_CCACHE)
    set(CMAKE_CXX_COMPILER_LAUNCHER ${WARPCHECK_CCACHE})
  endif()
endif()

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_package(embree 3.13 REQUIRED)
find_package(OpenEXR 3 REQUIRED)
find_package(Imath 3 REQUIRED)
find_package(assimp REQUIRED)  # mesh files (raytrace/scene/mesh_loader.h), linked PRIVATE
include(${CMAKE_CURRENT_SOURCE_DIR}/cmake/warpcheckFindOpenImageIO.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/cmake/warpcheckLibrary.cmake)
find_package(glm REQUIRED)
find_package(TBB REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
if(WARPCHECK_BUILD_PYTHON)
  include(${CMAKE_CURRENT_SOURCE_DIR}/cmake/warpcheckFindPython.cmake)
endif()

# Interface targets for warnings and flags (docs/design.md §9). No -ffast-math: results must be
# bit-identical across runs and thread counts (docs/design.md §8).
add_library(warpcheck_warnings INTERFACE)
target_compile_options(warpcheck_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                                                    -Wno-missing-field-initializers)
add_library(warpcheck_flags INTERFACE)
target_compile_options(warpcheck_flags INTERFACE -fno-fast-math -ffp-contract=off)
target_compile_definitions(warpcheck_flags INTERFACE GLM_FORCE_XYZW_ONLY GLM_ENABLE_EXPERIMENTAL
                                                     WARPCHECK_VERSION="${PROJECT_VERSION}")
install(TARGETS warpcheck_warnings warpcheck_flags EXPORT warpcheckTargets)

# Headers are included with their layer as prefix, <warpcheck/flow/ground_truth.h>, in the tree
# as after `cmake --install`, so a consumer's own camera.h can never shadow ours: the build
# include directory holds one link, warpcheck -> the source root.
set(WARPCHECK_BUILD_INCLUDE_DIR ${PROJECT_BINARY_DIR}/include)
file(MAKE_DIRECTORY ${WARPCHECK_BUILD_INCLUDE_DIR})
file(CREATE_LINK ${PROJECT_SOURCE_DIR} ${WARPCHECK_BUILD_INCLUDE_DIR}/warpcheck SYMBOLIC)

add_subdirectory(raytrace)
add_subdirectory(flow)
add_subdirectory(validate)

install(EXPORT warpcheckTargets NAMESPACE warpcheck:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/warpcheck)
configure_package_config_file(cmake/warpcheckConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/warpcheckConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/warpcheck)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/warpcheckConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/warpcheckConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/warpcheckConfigVersion.cmake
              cmake/warpcheckFindOpenImageIO.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/warpcheck)
install(DIRECTORY scenes/ DESTINATION ${CMAKE_INSTALL_DATADIR}/warpcheck/scenes)

if(WARPCHECK_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
