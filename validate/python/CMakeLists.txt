# `import warpcheck` (docs/python.md): the compiled `_warpcheck` (pybind11) and the package around
# it, a front-end beside the CLI over the same libraries (docs/design.md §1). The package is laid
# out in the build tree at <build>/python/warpcheck/, so that
#   PYTHONPATH=build/release/python python3 -c 'import warpcheck'
# works after a build, and `cmake --install` copies it into the interpreter's site-packages.
set(WARPCHECK_PYTHON_PACKAGE_DIR ${PROJECT_BINARY_DIR}/python/warpcheck)

pybind11_add_module(_warpcheck MODULE
  module.cpp numpy_buffers.cpp bind_raytrace.cpp bind_flow.cpp bind_validate.cpp)
target_link_libraries(_warpcheck PRIVATE warpcheck::report warpcheck_warnings)
set_target_properties(_warpcheck PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${WARPCHECK_PYTHON_PACKAGE_DIR})

set(warpcheck_python_files __init__.py __init__.pyi py.typed)
foreach(f ${warpcheck_python_files})
  configure_file(warpcheck/${f} ${WARPCHECK_PYTHON_PACKAGE_DIR}/${f} COPYONLY)
endforeach()

# Where `cmake --install` puts the package: the interpreter's own platlib (sysconfig), relative
# to the install prefix when it lies under it, so `cmake --install --prefix P` stays inside P.
execute_process(
  COMMAND ${Python_EXECUTABLE} -c "import sysconfig; print(sysconfig.get_path('platlib'))"
  OUTPUT_VARIABLE warpcheck_platlib OUTPUT_STRIP_TRAILING_WHITESPACE)
cmake_path(IS_PREFIX CMAKE_INSTALL_PREFIX "${warpcheck_platlib}" NORMALIZE warpcheck_under_prefix)
if(warpcheck_under_prefix)
  cmake_path(RELATIVE_PATH warpcheck_platlib BASE_DIRECTORY ${CMAKE_INSTALL_PREFIX})
endif()
set(WARPCHECK_PYTHON_INSTALL_DIR "${warpcheck_platlib}" CACHE STRING
    "Directory (relative to the install prefix, or absolute) that receives the warpcheck package")
install(TARGETS _warpcheck LIBRARY DESTINATION ${WARPCHECK_PYTHON_INSTALL_DIR}/warpcheck)
list(TRANSFORM warpcheck_python_files PREPEND warpcheck/ OUTPUT_VARIABLE warpcheck_python_sources)
install(FILES ${warpcheck_python_sources} DESTINATION ${WARPCHECK_PYTHON_INSTALL_DIR}/warpcheck)
