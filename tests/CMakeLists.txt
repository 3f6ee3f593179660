# SPDX-License-Identifier: GPL-3.0-or-later
# Every test is a ctest test with a label: cpp, python, blender (and slow, ui
# where they apply), so `ctest -L cpp` runs a subset.
find_package(GTest REQUIRED)

add_executable(skinkit_cpp_tests
  cpp/test_skeleton.cpp
  cpp/test_influences.cpp
  cpp/test_skinning.cpp
  cpp/test_capi.cpp)
target_include_directories(skinkit_cpp_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/cpp)
target_link_libraries(skinkit_cpp_tests PRIVATE skinkit skinkit_core GTest::gtest GTest::gtest_main)
include(GoogleTest)
gtest_discover_tests(skinkit_cpp_tests PROPERTIES LABELS cpp)

# Plain-Python tests of skinkit.core against the built add-on folder.
add_test(NAME python_core
  COMMAND ${SKINKIT_PYTHON} -m pytest -q ${CMAKE_CURRENT_SOURCE_DIR}/python
  WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
set_tests_properties(python_core PROPERTIES LABELS python
  ENVIRONMENT "SKINKIT_ADDONS_DIR=${CMAKE_BINARY_DIR}/addons;PYTHONDONTWRITEBYTECODE=1")

# Blender background tests: one ctest test per script in tests/blender/ named
# test_*.py, run on its fixture by tests/blender/run_blender_test.sh.
file(GLOB SKINKIT_BLENDER_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/blender/test_*.py)
foreach(script ${SKINKIT_BLENDER_TESTS})
  get_filename_component(name ${script} NAME_WE)
  add_test(NAME blender_${name}
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/blender/run_blender_test.sh ${SKINKIT_BLENDER} ${CMAKE_BINARY_DIR} ${script})
  set_tests_properties(blender_${name} PROPERTIES LABELS blender TIMEOUT 600)
endforeach()

# UI tests: the real Blender window under Xvfb with Mesa's software OpenGL.
find_program(SKINKIT_XVFB_RUN xvfb-run)
if(SKINKIT_XVFB_RUN)
  add_test(NAME ui_viewport_live
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/ui/run_ui_test.sh ${SKINKIT_BLENDER} ${CMAKE_BINARY_DIR}
            ${CMAKE_SOURCE_DIR}/blend_fixtures/01_bend_tube.blend
            ${CMAKE_CURRENT_SOURCE_DIR}/ui/test_viewport_live.py)
  set_tests_properties(ui_viewport_live PROPERTIES LABELS ui TIMEOUT 400)
else()
  message(STATUS "xvfb-run not found: UI tests not registered")
endif()
