# The Python package `xacktr` (docs/python.md): a pybind11 extension module over the library plus
# the pure-Python layer in python/xacktr/. Built into <build>/python/xacktr/, importable with
# PYTHONPATH=<build>/python by the Python that has Debian's numpy (/usr/bin/python3 by default:
# XACKTR_PYTHON chooses another).
set(XACKTR_PYTHON "/usr/bin/python3" CACHE FILEPATH "Python interpreter the module is built for")
set(Python_EXECUTABLE ${XACKTR_PYTHON})
set(PYBIND11_FINDPYTHON ON)
find_package(Python COMPONENTS Interpreter Development.Module QUIET)
if(Python_FOUND)
  find_package(pybind11 CONFIG QUIET)
endif()
if(NOT Python_FOUND OR NOT pybind11_FOUND)
  message(STATUS "xacktr: Python module not built (needs ${XACKTR_PYTHON} and pybind11-dev; scripts/install-deps.sh)")
  return()
endif()
message(STATUS "xacktr: Python module for ${Python_EXECUTABLE} (Python ${Python_VERSION})")

file(GLOB python_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
pybind11_add_module(xacktr_python MODULE NO_EXTRAS ${python_sources})  # no LTO: the static libraries are not built for it
set_target_properties(xacktr_python PROPERTIES OUTPUT_NAME _xacktr LIBRARY_OUTPUT_DIRECTORY
                                                                 ${CMAKE_CURRENT_BINARY_DIR}/xacktr)
target_link_libraries(xacktr_python PRIVATE xacktr::runtime)
file(GLOB python_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/xacktr/*.py)
foreach(f ${python_files})
  get_filename_component(name ${f} NAME)
  configure_file(${f} ${CMAKE_CURRENT_BINARY_DIR}/xacktr/${name} COPYONLY)
endforeach()
set(XACKTR_PYTHON_DIR ${CMAKE_CURRENT_BINARY_DIR} PARENT_SCOPE)
set(XACKTR_PYTHON_EXECUTABLE ${Python_EXECUTABLE} PARENT_SCOPE)
