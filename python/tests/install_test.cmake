# `cmake --install` of the build into PREFIX, then `import vservo` with only the installed package on
# the path: the module must load (its RPATH finds libvservo*.so in PREFIX) and run a control step.
file(REMOVE_RECURSE ${PREFIX})
execute_process(COMMAND ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${PREFIX} RESULT_VARIABLE rc OUTPUT_QUIET)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "cmake --install failed (${rc})")
endif()
set(code "import sys, vservo, numpy as np\n\
assert vservo.__file__.startswith(sys.argv[1]), vservo.__file__\n\
c = vservo.PointIbvs(vservo.PointIbvsSettings(), 4)\n\
xy = np.array([[-0.1, 0.1, 0.1, -0.1], [-0.1, -0.1, 0.1, 0.1]])\n\
c.set_desired(xy, np.ones(4))\n\
st, v = c.step(xy * 1.1, np.ones(4))\n\
assert st == vservo.StepStatus.Ok and np.linalg.norm(v) > 0\n\
print('installed vservo', vservo.__version__, 'at', vservo.__file__)\n")
execute_process(COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${PREFIX}/${PY_DIR} ${PYTHON} -c "${code}" ${PREFIX}
  WORKING_DIRECTORY ${PREFIX} RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "import vservo from ${PREFIX}/${PY_DIR} failed (${rc})")
endif()
