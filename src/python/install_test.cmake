# ctest python_module_install: `cmake --install` of the built project under BUILD_DIR/python-install-test,
# then the installed module imported by PYTHON from PREFIX/INSTALL_DIR (and not from the build tree).
set(prefix ${BUILD_DIR}/python-install-test)
file(REMOVE_RECURSE ${prefix})
execute_process(COMMAND ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${prefix} RESULT_VARIABLE rc OUTPUT_QUIET)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "cmake --install failed: ${rc}")
endif()
file(GLOB installed ${prefix}/${INSTALL_DIR}/gombf*.so)
if(NOT installed)
  message(FATAL_ERROR "cmake --install put no gombf*.so into ${prefix}/${INSTALL_DIR}")
endif()
set(ENV{PYTHONPATH} ${prefix}/${INSTALL_DIR})
execute_process(COMMAND ${PYTHON} -c "import gombf; print(gombf.__file__); print(len(gombf.arkit_blendshape_names()))"
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT out MATCHES "^${prefix}/${INSTALL_DIR}/gombf[^\n]*\n52")
  message(FATAL_ERROR "importing the installed module failed (${rc}): ${out}${err}")
endif()
message(STATUS "imported ${out}")
