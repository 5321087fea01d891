# Python bindings: the extension module vservo._vservo (pybind11) and the package python/vservo/
# (docs/python.md). The build tree gets a ready package in ${PROJECT_BINARY_DIR}/python/vservo:
#   PYTHONPATH=build/python python3 -c "import vservo"
# `cmake --install` puts the package into the prefix's Python path (VSERVO_PYTHON_INSTALL_DIR,
# from Python's sysconfig; Debian: lib/python3.X/dist-packages, which is on sys.path for the
# prefix /usr/local).

# Debian's interpreter (its python3-numpy, python3-pytest...), not one earlier on PATH (pyenv,
# conda): pass -DPython3_EXECUTABLE=... to choose another.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter of the bindings")
endif()
find_package(Python3 3.8 REQUIRED COMPONENTS Interpreter Development.Module)
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 2.6 CONFIG REQUIRED)
execute_process(COMMAND ${Python3_EXECUTABLE} -c "import numpy" RESULT_VARIABLE vservo_numpy_rc OUTPUT_QUIET ERROR_QUIET)
if(NOT vservo_numpy_rc EQUAL 0)
  message(FATAL_ERROR "vservo Python bindings: ${Python3_EXECUTABLE} has no numpy (scripts/install-deps.sh installs python3-numpy), or configure with -DVSERVO_PYTHON=OFF")
endif()

if(NOT VSERVO_PYTHON_INSTALL_DIR)
  execute_process(COMMAND ${Python3_EXECUTABLE} -c [=[
import os, sysconfig
scheme = sysconfig.get_default_scheme() if hasattr(sysconfig, "get_default_scheme") else sysconfig._get_default_scheme()
p = sysconfig.get_path("platlib", scheme, vars={"base": "/PREFIX", "platbase": "/PREFIX"})
# Debian's posix_local scheme maps the prefix /usr to /usr/local/lib/python3.X/dist-packages:
# relative to a CMake prefix (default /usr/local) that is lib/python3.X/dist-packages.
root = "/PREFIX/local" if p.startswith("/PREFIX/local/") else "/PREFIX"
print(os.path.relpath(p, root), end="")
]=] OUTPUT_VARIABLE vservo_py_dir RESULT_VARIABLE vservo_py_rc)
  if(NOT vservo_py_rc EQUAL 0 OR vservo_py_dir STREQUAL "")
    set(vservo_py_dir lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/site-packages)
  endif()
  set(VSERVO_PYTHON_INSTALL_DIR ${vservo_py_dir} CACHE STRING "Where `cmake --install` puts the vservo package, relative to the prefix")
endif()
message(STATUS "vservo: Python bindings for ${Python3_EXECUTABLE} (${Python3_VERSION}), installed into <prefix>/${VSERVO_PYTHON_INSTALL_DIR}")

set(vservo_py_package ${PROJECT_BINARY_DIR}/python/vservo)
# NO_EXTRAS: no link-time optimisation (its link took minutes; a Python step measured 2.41 us with
# it, 2.47 us without, within the noise: docs/performance.md) and no strip.
pybind11_add_module(vservo_python MODULE NO_EXTRAS
  src/module.cpp
  src/enums.cpp
  src/bind_geometry.cpp
  src/bind_control.cpp
  src/bind_robots.cpp
  src/bind_planning.cpp
  src/bind_loop.cpp
  src/bind_experiments.cpp
  src/bind_vision.cpp
  src/bind_real_images.cpp
  src/bind_hexapod.cpp)
target_link_libraries(vservo_python PRIVATE vservo::vservo)
target_include_directories(vservo_python PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_options(vservo_python PRIVATE -Wall -Wextra)
# Installed: the module finds libvservo*.so in the prefix's library folder.
file(RELATIVE_PATH vservo_py_to_lib /PREFIX/${VSERVO_PYTHON_INSTALL_DIR}/vservo /PREFIX/${CMAKE_INSTALL_LIBDIR})
set_target_properties(vservo_python PROPERTIES
  OUTPUT_NAME _vservo
  LIBRARY_OUTPUT_DIRECTORY ${vservo_py_package}
  INSTALL_RPATH "$ORIGIN/${vservo_py_to_lib}")

# The pure-Python part of the package, copied next to the module at every build.
# With the type stubs of the extension module (_vservo.pyi, from gen_stubs.py) and py.typed.
file(GLOB vservo_py_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/vservo/*.py
  ${CMAKE_CURRENT_SOURCE_DIR}/vservo/*.pyi ${CMAKE_CURRENT_SOURCE_DIR}/vservo/py.typed)
set(vservo_py_copied)
foreach(f IN LISTS vservo_py_sources)
  get_filename_component(n ${f} NAME)
  add_custom_command(OUTPUT ${vservo_py_package}/${n}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${f} ${vservo_py_package}/${n}
    DEPENDS ${f} COMMENT "vservo Python package: ${n}")
  list(APPEND vservo_py_copied ${vservo_py_package}/${n})
endforeach()
add_custom_target(vservo_python_package ALL DEPENDS ${vservo_py_copied})
add_dependencies(vservo_python vservo_python_package)

install(TARGETS vservo_python LIBRARY DESTINATION ${VSERVO_PYTHON_INSTALL_DIR}/vservo)
install(FILES ${vservo_py_sources} DESTINATION ${VSERVO_PYTHON_INSTALL_DIR}/vservo)

# ---- tests (label python; not in the sanitizer build, which has VSERVO_PYTHON=OFF) ----
if(VSERVO_BUILD_TESTS)
  set(vservo_py_env
    "PYTHONPATH=${PROJECT_BINARY_DIR}/python"
    "PYTHONDONTWRITEBYTECODE=1"
    "VSERVO_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
    "VSERVO_CLI=$<TARGET_FILE:vservo_cli>")
  # pytest (python/tests): the API, errors, a run bit for bit as the command line, Ctrl-C, Python
  # robots in the loop.
  add_test(NAME python_pytest
    COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
      --ignore=${CMAKE_CURRENT_SOURCE_DIR}/tests/test_properties.py ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  # Property-based tests (python3-hypothesis): hostile arguments to every public function that
  # takes arrays or indices, each case in a worker process under a timeout (python/tests/test_properties.py).
  add_test(NAME python_properties
    COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_properties.py)
  # The shipped type stubs (python/vservo/_vservo.pyi) are what the built module gives: they cannot drift.
  add_test(NAME python_stubs
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/gen_stubs.py --check ${CMAKE_CURRENT_SOURCE_DIR}/vservo/_vservo.pyi)
  # The examples (examples/python/) and the notebook (examples/notebooks/), run as a user would.
  file(GLOB vservo_py_examples ${PROJECT_SOURCE_DIR}/examples/python/*.py)
  set(vservo_py_tests python_pytest python_properties python_stubs)
  foreach(ex IN LISTS vservo_py_examples)
    get_filename_component(n ${ex} NAME_WE)
    add_test(NAME python_example_${n} COMMAND ${Python3_EXECUTABLE} ${ex})
    list(APPEND vservo_py_tests python_example_${n})
  endforeach()
  file(GLOB vservo_notebooks ${PROJECT_SOURCE_DIR}/examples/notebooks/*.ipynb)
  foreach(nb IN LISTS vservo_notebooks)
    get_filename_component(n ${nb} NAME_WE)
    add_test(NAME python_notebook_${n}
      COMMAND ${Python3_EXECUTABLE} -m nbconvert --to notebook --execute --ExecutePreprocessor.timeout=120
        --output-dir ${CMAKE_CURRENT_BINARY_DIR}/notebooks ${nb})
    list(APPEND vservo_py_tests python_notebook_${n})
  endforeach()
  # `cmake --install` into a fresh prefix, then `import vservo` from there only.
  add_test(NAME python_install
    COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DPREFIX=${CMAKE_CURRENT_BINARY_DIR}/install_test
      -DPY_DIR=${VSERVO_PYTHON_INSTALL_DIR} -DPYTHON=${Python3_EXECUTABLE}
      -P ${CMAKE_CURRENT_SOURCE_DIR}/tests/install_test.cmake)
  list(APPEND vservo_py_tests python_install)
  set_tests_properties(${vservo_py_tests} PROPERTIES LABELS python TIMEOUT 300
    ENVIRONMENT "${vservo_py_env}")
  # The install test must not see the build tree's package.
  set_tests_properties(python_install PROPERTIES ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
endif()
