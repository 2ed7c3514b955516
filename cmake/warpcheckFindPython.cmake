# Finds what the Python package (validate/python, docs/python.md) needs: an interpreter with its
# development headers and numpy, and pybind11 (Debian: python3-dev via pybind11-dev,
# python3-numpy, python3-pybind11). Sets WARPCHECK_PYTHON_FOUND; without them the package is
# skipped with a message, the rest of the build is unchanged.
#
# Debian's python3-numpy and python3-pybind11 serve the system interpreter, so it is preferred
# over another python3 earlier on PATH (pyenv, a virtualenv without numpy); pass
# -DPython_EXECUTABLE=... to choose another one.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
set(WARPCHECK_PYTHON_FOUND OFF)
find_package(Python 3.9 COMPONENTS Interpreter Development.Module NumPy)
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 2.10 CONFIG QUIET)
if(Python_FOUND AND Python_NumPy_FOUND AND pybind11_FOUND)
  set(WARPCHECK_PYTHON_FOUND ON)
  message(STATUS "warpcheck: Python package with ${Python_EXECUTABLE} (${Python_VERSION}), "
                 "numpy ${Python_NumPy_VERSION}, pybind11 ${pybind11_VERSION}")
else()
  message(STATUS "warpcheck: Python package skipped (needs Python 3 development files, numpy and "
                 "pybind11: apt-get install pybind11-dev python3-pybind11 python3-numpy)")
endif()
