# The Python package `keyfit` (docs/python.md): the extension module keyfit._keyfit over the
# conversion layer (module.cc) and the package's Python files, assembled in BUILD/python/keyfit/
# (so PYTHONPATH=BUILD/python imports it; `make python` installs it for the user). Debian's
# python3 by default (-DPython_EXECUTABLE=... for another), with Debian's pybind11 and numpy.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python 3.9 COMPONENTS Interpreter Development.Module)
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 2.6 CONFIG QUIET)
if(NOT Python_FOUND OR NOT pybind11_FOUND)
  message(STATUS "keyfit: no Python package (needs python3-dev, pybind11-dev; make deps installs them)")
  return()
endif()
set(keyfit_python_dir ${CMAKE_CURRENT_BINARY_DIR}/keyfit)
pybind11_add_module(_keyfit NO_EXTRAS module.cc)
target_link_libraries(_keyfit PRIVATE keyfit)
target_compile_options(_keyfit PRIVATE -Wall -Wextra)
set_target_properties(_keyfit PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${keyfit_python_dir})
set(keyfit_python_files __init__.py _keyfit.pyi py.typed)
set(keyfit_python_copies)
foreach(f ${keyfit_python_files})
  add_custom_command(OUTPUT ${keyfit_python_dir}/${f}
    COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/keyfit/${f} ${keyfit_python_dir}/${f}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/keyfit/${f})
  list(APPEND keyfit_python_copies ${keyfit_python_dir}/${f})
endforeach()
add_custom_target(keyfit_python ALL DEPENDS _keyfit ${keyfit_python_copies})
set(KEYFIT_PYTHON_DIR ${CMAKE_CURRENT_BINARY_DIR} PARENT_SCOPE)
set(KEYFIT_PYTHON_EXECUTABLE ${Python_EXECUTABLE} PARENT_SCOPE)
