# The Python module `tofarm` (pybind11) and its pytest suite (docs/python.md).
#
# Built for Debian's Python 3 (/usr/bin/python3 by default), which sees Debian's NumPy; another
# interpreter can be chosen with -DPython3_EXECUTABLE=... . The package is laid out in the build
# folder as python/tofarm/{__init__.py,_tofarm*.so}: PYTHONPATH=<build>/python imports it.
set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH
    "The Python interpreter the tofarm module is built for")
find_package(Python3 REQUIRED COMPONENTS Interpreter Development NumPy)
find_package(pybind11 CONFIG REQUIRED)

pybind11_add_module(_tofarm MODULE
  tofarm_module.cc
  tof_bindings.cc
  targets_bindings.cc
  arm_bindings.cc
  sim_bindings.cc
  timing_bindings.cc
)
target_link_libraries(_tofarm PRIVATE tofarm::studies tofarm::targets Python3::NumPy)
set_target_properties(_tofarm PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/tofarm)
configure_file(tofarm/__init__.py ${CMAKE_CURRENT_BINARY_DIR}/tofarm/__init__.py COPYONLY)

set(TOFARM_PYTHON_INSTALL_DIR
    "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages"
    CACHE STRING "Where `cmake --install` puts the tofarm package, relative to the prefix")
install(TARGETS _tofarm LIBRARY DESTINATION ${TOFARM_PYTHON_INSTALL_DIR}/tofarm)
install(FILES tofarm/__init__.py DESTINATION ${TOFARM_PYTHON_INSTALL_DIR}/tofarm)

if(TOFARM_BUILD_TESTS)
  # One ctest entry running the whole pytest suite; tests that need the real SR4000 frames
  # skip when ../shared/data/sr4000 is absent.
  add_test(NAME python_tests
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
                   ${CMAKE_CURRENT_SOURCE_DIR}/tests
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(python_tests PROPERTIES ENVIRONMENT
    "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR};TOFARM_SHARED_DIR=${PROJECT_SOURCE_DIR}/../shared;TOFARM_BINARY=$<TARGET_FILE:tofarm>;TOFARM_BUILD_DIR=${PROJECT_BINARY_DIR};MPLBACKEND=Agg")
endif()
