# The `gombf` Python module (pybind11), built into <build>/python/ and installed beside the library.
#
# The interpreter: -DPython3_EXECUTABLE=... if given, else the first of `python3` on PATH and
# /usr/bin/python3 that can import numpy (the module takes and returns NumPy arrays). On Debian that is
# /usr/bin/python3 with python3-numpy, also when a pyenv or other python3 without numpy comes first on
# PATH. The module only loads into the Python version it was built for.
if(NOT Python3_EXECUTABLE)
  find_program(GOMBF_PATH_PYTHON3 NAMES python3 NO_CACHE)
  foreach(candidate ${GOMBF_PATH_PYTHON3} /usr/bin/python3)
    if(EXISTS ${candidate})
      execute_process(COMMAND ${candidate} -c "import numpy" RESULT_VARIABLE has_numpy OUTPUT_QUIET ERROR_QUIET)
      if(has_numpy EQUAL 0)
        set(Python3_EXECUTABLE ${candidate} CACHE FILEPATH "The Python the gombf module is built for")
        break()
      endif()
      list(APPEND GOMBF_PYTHONS_WITHOUT_NUMPY ${candidate})
    endif()
  endforeach()
  if(NOT Python3_EXECUTABLE)
    message(FATAL_ERROR "The gombf Python module needs a python3 with numpy; none of ${GOMBF_PYTHONS_WITHOUT_NUMPY} "
                        "has it. Install python3-numpy (scripts/debian-packages.txt), or configure with "
                        "-DPython3_EXECUTABLE=/path/to/python3, or -DGOMBF_BUILD_PYTHON=OFF.")
  endif()
endif()
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.6 CONFIG REQUIRED)
message(STATUS "gombf Python module for ${Python3_EXECUTABLE} (Python ${Python3_VERSION})")

pybind11_add_module(gombf_python MODULE gombf_module.cc)
set(GOMBF_PYTHON_OUTPUT_DIR ${PROJECT_BINARY_DIR}/python)
set_target_properties(gombf_python PROPERTIES OUTPUT_NAME gombf LIBRARY_OUTPUT_DIRECTORY ${GOMBF_PYTHON_OUTPUT_DIR})
target_compile_options(gombf_python PRIVATE ${GOMBF_WARNINGS})
target_link_libraries(gombf_python PRIVATE gombf fmt::fmt)  # fmt: gombf_module.cc formats messages itself
target_compile_definitions(gombf_python PRIVATE GOMBF_PYTHON_EXECUTABLE="${Python3_EXECUTABLE}")

# Installed into lib/pythonX.Y/dist-packages (Debian's python3 searches /usr/local/lib/pythonX.Y/dist-packages,
# the default prefix) or site-packages (other Pythons), relative to CMAKE_INSTALL_PREFIX; set
# GOMBF_PYTHON_INSTALL_DIR to choose (a relative path is taken under the prefix).
if(NOT GOMBF_PYTHON_INSTALL_DIR)
  execute_process(
    COMMAND ${Python3_EXECUTABLE} -c
            "import sys; print('lib/python%d.%d/%s' % (sys.version_info[0], sys.version_info[1], 'dist-packages' if any(p.endswith('dist-packages') for p in sys.path) else 'site-packages'))"
    OUTPUT_VARIABLE default_python_dir OUTPUT_STRIP_TRAILING_WHITESPACE)
  set(GOMBF_PYTHON_INSTALL_DIR ${default_python_dir} CACHE STRING "Where `cmake --install` puts the gombf Python module")
endif()
install(TARGETS gombf_python LIBRARY DESTINATION ${GOMBF_PYTHON_INSTALL_DIR})

if(GOMBF_BUILD_TESTS)
  # The pytest suite (gombf_module_test.py), run by the interpreter the module was built for. It finds
  # the face model like the C++ tests ($GOMBF_MODEL, else ../shared/data/ict-facekit imported into the
  # build tree) and trains its own small tracker with the CLI.
  execute_process(COMMAND ${Python3_EXECUTABLE} -c "import pytest" RESULT_VARIABLE has_pytest OUTPUT_QUIET ERROR_QUIET)
  if(NOT has_pytest EQUAL 0)
    message(FATAL_ERROR "The gombf Python tests need pytest for ${Python3_EXECUTABLE}: install python3-pytest "
                        "(scripts/debian-packages.txt), or configure with -DGOMBF_BUILD_TESTS=OFF or -DGOMBF_BUILD_PYTHON=OFF.")
  endif()
  add_test(NAME python_module
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider -rs ${CMAKE_CURRENT_SOURCE_DIR}
           WORKING_DIRECTORY ${PROJECT_BINARY_DIR})
  set_tests_properties(python_module PROPERTIES
    LABELS python TIMEOUT 900
    ENVIRONMENT "GOMBF_CLI=$<TARGET_FILE:gombf_cli>;GOMBF_BINARY_DIR=${PROJECT_BINARY_DIR};GOMBF_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
    ENVIRONMENT_MODIFICATION "PYTHONPATH=path_list_prepend:${GOMBF_PYTHON_OUTPUT_DIR}")
  if(NOT IS_ABSOLUTE ${GOMBF_PYTHON_INSTALL_DIR})
    add_test(NAME python_module_install
             COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DPYTHON=${Python3_EXECUTABLE}
                     -DINSTALL_DIR=${GOMBF_PYTHON_INSTALL_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/install_test.cmake)
    set_tests_properties(python_module_install PROPERTIES LABELS "python;install" TIMEOUT 300)
  endif()
endif()
