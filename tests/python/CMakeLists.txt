# The Python package's tests (pytest from Debian's python3-pytest), one ctest entry per file so
# `ctest -j` runs them side by side. They import the package from the build tree and compare it
# with the CLI (WARPCHECK_EXE).
set(warpcheck_python_tests
  test_versus_cli test_independent test_validate test_errors test_example test_install)
foreach(t ${warpcheck_python_tests})
  add_test(NAME python.${t}
           COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider
                   ${CMAKE_CURRENT_SOURCE_DIR}/${t}.py)
  set_tests_properties(python.${t} PROPERTIES TIMEOUT 600 ENVIRONMENT
    "PYTHONPATH=${PROJECT_BINARY_DIR}/python;WARPCHECK_EXE=$<TARGET_FILE:warpcheck>;WARPCHECK_SOURCE_DIR=${PROJECT_SOURCE_DIR};WARPCHECK_BUILD_DIR=${PROJECT_BINARY_DIR}")
endforeach()
