# The Python module `pickplan` (pybind11) for Debian's /usr/bin/python3: a package at
# ${CMAKE_BINARY_DIR}/python/pickplan (__init__.py + the compiled _pickplan), so
# PYTHONPATH=build/release/python /usr/bin/python3 -c "import pickplan" works; installed by
# `cmake --install` (when it was built) into the interpreter's layout under the prefix.
set(PYBIND11_FINDPYTHON ON)
set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "the Python the module is built for")
find_package(pybind11 CONFIG REQUIRED)

set(PICKPLAN_PYTHON_DIR ${CMAKE_BINARY_DIR}/python/pickplan)
pybind11_add_module(pickplan_python MODULE src/module.cpp src/common.cpp src/mesh.cpp src/robot.cpp
  src/grasp.cpp src/database.cpp src/sim.cpp
  src/motion.cpp src/path_constraint.cpp src/pick.cpp src/settings.cpp src/view.cpp)
set_target_properties(pickplan_python PROPERTIES OUTPUT_NAME _pickplan
  LIBRARY_OUTPUT_DIRECTORY ${PICKPLAN_PYTHON_DIR})
target_include_directories(pickplan_python PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(pickplan_python PRIVATE pickplan::geometry pickplan::collision
  pickplan::motion pickplan::robot pickplan::hand pickplan::grasp pickplan::db pickplan::sim pickplan::pipeline pickplan::viewer)
# The package's __init__.py, copied again whenever it changes (configure_file's input is a
# configure dependency).
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/pickplan/__init__.py ${PICKPLAN_PYTHON_DIR}/__init__.py
               COPYONLY)
add_custom_command(TARGET pickplan_python POST_BUILD
  # The type stub (_pickplan.pyi, py.typed) from the signatures the module records.
  COMMAND ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/tools/stubgen.py ${PICKPLAN_PYTHON_DIR}
  VERBATIM)

# PREFIX/lib/pythonX.Y/dist-packages: on Debian's sys.path for the prefix /usr/local.
set(PICKPLAN_PYTHON_SITE lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages)
# OPTIONAL: a build of the program alone (the `app` preset) installs without the module.
install(TARGETS pickplan_python LIBRARY DESTINATION ${PICKPLAN_PYTHON_SITE}/pickplan OPTIONAL)
install(FILES ${PICKPLAN_PYTHON_DIR}/__init__.py ${PICKPLAN_PYTHON_DIR}/_pickplan.pyi
              ${PICKPLAN_PYTHON_DIR}/py.typed
        DESTINATION ${PICKPLAN_PYTHON_SITE}/pickplan OPTIONAL)

if(PICKPLAN_BUILD_TESTS)
  add_test(NAME Python.pytest
    COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(Python.pytest PROPERTIES ENVIRONMENT
    "PYTHONPATH=${CMAKE_BINARY_DIR}/python;PICKPLAN_SOURCE_DIR=${PROJECT_SOURCE_DIR};PICKPLAN_SHARED_DATA=${PICKPLAN_SHARED_DATA}"
    TIMEOUT 600)
endif()
