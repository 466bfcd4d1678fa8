# The grainfit Python module (pybind11), built for Debian's /usr/bin/python3: the interpreter
# whose python3-numpy, python3-pybind11 and python3-pytest scripts/deps.sh installs, whatever
# `python3` comes first on PATH. The package lands in ${CMAKE_CURRENT_BINARY_DIR}:
#   PYTHONPATH=build/python /usr/bin/python3 -c "import grainfit"
if(NOT GRAINFIT_PYTHON)
  message(STATUS "grainfit: Python module: off (GRAINFIT_PYTHON=OFF)")
  return()
endif()
if(GRAINFIT_SANITIZE OR GRAINFIT_FUZZ)
  # An instrumented extension cannot be loaded by the uninstrumented interpreter (the sanitizer
  # runtime must come first in the process), so these builds leave the module out.
  message(STATUS "grainfit: Python module: off in sanitizer and fuzzing builds")
  return()
endif()

# pybind11's CMake files find the interpreter through these (the new FindPython and the old
# FindPythonInterp spelling); set both before find_package so that neither looks on PATH.
set(GRAINFIT_PYTHON_INTERPRETER /usr/bin/python3 CACHE FILEPATH "The Python the grainfit module is built and tested for")
set(Python_EXECUTABLE ${GRAINFIT_PYTHON_INTERPRETER})
set(PYTHON_EXECUTABLE ${GRAINFIT_PYTHON_INTERPRETER})
find_package(pybind11 CONFIG QUIET)
if(NOT pybind11_FOUND)
  # CI must fail here, not skip the module and its tests.
  message(FATAL_ERROR "grainfit: GRAINFIT_PYTHON is ON but pybind11 was not found for ${GRAINFIT_PYTHON_INTERPRETER}: "
                      "run scripts/deps.sh (Debian pybind11-dev, python3-pybind11, python3-numpy, python3-pytest), "
                      "or configure with -DGRAINFIT_PYTHON=OFF")
endif()

# The extension is a shared object: the static libraries it links must be position independent.
# -fno-semantic-interposition keeps GCC inlining across functions as it does without -fPIC, so
# that the engine is as fast in `dem` as before.
set(grainfit_python_libraries grainfit_core grainfit_config grainfit_hdf5 grainfit_plot grainfit_scene grainfit_calibrate)
foreach(lib ${grainfit_python_libraries})
  set_target_properties(${lib} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    target_compile_options(${lib} PRIVATE -fno-semantic-interposition)
  endif()
endforeach()

set(package_dir ${CMAKE_CURRENT_BINARY_DIR}/grainfit)
pybind11_add_module(grainfit_python NO_EXTRAS
  src/module.cpp
  src/interrupt.cpp
  src/scene_bindings.cpp
  src/eval_params.cpp
  src/calibrate_bindings.cpp
)
target_link_libraries(grainfit_python PRIVATE grainfit::scene grainfit::calibrate)
set_target_properties(grainfit_python PROPERTIES OUTPUT_NAME _grainfit LIBRARY_OUTPUT_DIRECTORY ${package_dir})

# The pure-Python part of the package next to the extension, copied at every build.
file(GLOB package_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/grainfit/*.py)
add_custom_command(TARGET grainfit_python POST_BUILD
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${package_sources} ${package_dir}
  COMMENT "grainfit: Python package into ${package_dir}")

# Which interpreter, and the versions found: the top-level summary says what was built.
execute_process(COMMAND ${GRAINFIT_PYTHON_INTERPRETER} -c "import numpy; print(numpy.__version__)"
                OUTPUT_VARIABLE numpy_version OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE numpy_missing)
if(numpy_missing)
  message(FATAL_ERROR "grainfit: NumPy is missing for ${GRAINFIT_PYTHON_INTERPRETER}: run scripts/deps.sh "
                      "(Debian python3-numpy), or configure with -DGRAINFIT_PYTHON=OFF")
endif()
message(STATUS "grainfit: Python module: on, for ${GRAINFIT_PYTHON_INTERPRETER} (Python ${PYTHON_VERSION_STRING}${Python_VERSION}, "
               "pybind11 ${pybind11_VERSION}, NumPy ${numpy_version}), in ${package_dir}")

if(GRAINFIT_BUILD_TESTS)
  execute_process(COMMAND ${GRAINFIT_PYTHON_INTERPRETER} -c "import pytest"
                  RESULT_VARIABLE pytest_missing OUTPUT_QUIET ERROR_QUIET)
  if(pytest_missing)
    message(FATAL_ERROR "grainfit: pytest is missing for ${GRAINFIT_PYTHON_INTERPRETER}: run scripts/deps.sh "
                        "(Debian python3-pytest), or configure with -DGRAINFIT_PYTHON=OFF")
  endif()
  # The module's tests run under ctest, so that CI runs them; they call the dem and calibrate
  # binaries of this build to compare against.
  set(python_test_env
      PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR}
      GRAINFIT_DEM=$<TARGET_FILE:dem>
      GRAINFIT_CALIBRATE=$<TARGET_FILE:calibrate>
      GRAINFIT_SOURCE_DIR=${PROJECT_SOURCE_DIR}
      PYTHONDONTWRITEBYTECODE=1)
  add_test(NAME python_module
           COMMAND ${GRAINFIT_PYTHON_INTERPRETER} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(python_module PROPERTIES ENVIRONMENT "${python_test_env}" TIMEOUT 600)
  add_test(NAME python_example_grainlearning
           COMMAND ${GRAINFIT_PYTHON_INTERPRETER} ${CMAKE_CURRENT_SOURCE_DIR}/examples/grainlearning_loop.py --quick
                   --output ${CMAKE_CURRENT_BINARY_DIR}/example_grainlearning
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(python_example_grainlearning PROPERTIES ENVIRONMENT "${python_test_env}" TIMEOUT 300)
  add_test(NAME python_example_scene
           COMMAND ${GRAINFIT_PYTHON_INTERPRETER} ${CMAKE_CURRENT_SOURCE_DIR}/examples/run_scene_plot.py --small
                   --output ${CMAKE_CURRENT_BINARY_DIR}/example_scene
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(python_example_scene PROPERTIES ENVIRONMENT "${python_test_env}" TIMEOUT 300)
endif()
