# SPDX-License-Identifier: GPL-3.0-or-later
# Every test is a ctest test with a label: cpp, python, blender (and slow, ui
# where they apply), so `ctest -L cpp` runs a subset.
find_package(GTest REQUIRED)

add_executable(skinkit_cpp_tests
  cpp/test_skeleton.cpp
  cpp/test_influences.cpp
  cpp/test_skinning.cpp
  cpp/test_capi.cpp
  cpp/test_methods.cpp
  cpp/test_parallel.cpp
  cpp/test_cor.cpp
  cpp/test_ik.cpp
  cpp/test_concurrency.cpp
  cpp/test_auto_weights.cpp)
target_include_directories(skinkit_cpp_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/cpp)
target_link_libraries(skinkit_cpp_tests PRIVATE skinkit skinkit_core GTest::gtest GTest::gtest_main)
include(GoogleTest)
gtest_discover_tests(skinkit_cpp_tests PROPERTIES LABELS cpp)

# Fuzz targets of the C ABI; without SKINKIT_FUZZ, replay tests of their
# corpora and regressions (labels cpp, fuzz-regression).
add_subdirectory(fuzz)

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
  # 77: a test of the script cannot run on this Blender (harness.skip), shown as skipped.
  set_tests_properties(blender_${name} PROPERTIES LABELS "blender;blender-binary" TIMEOUT 600
    SKIP_RETURN_CODE 77)
endforeach()

# The same scripts on official Blender as a Python module (PyPI's bpy), one
# virtual environment per version in build/bpy/VERSION (scripts/setup.sh
# --with-bpy makes them; the matrix is in scripts/setup-bpy.sh). A version
# that could not be installed leaves build/bpy/VERSION/SKIPPED: its one test
# reports the reason and is skipped, or fails where SKINKIT_REQUIRE_BLENDERS=1
# at test time (.ci/run): every Blender test of that version would vanish.
file(GLOB SKINKIT_BPY_DIRS LIST_DIRECTORIES true ${CMAKE_BINARY_DIR}/bpy/*)
foreach(dir ${SKINKIT_BPY_DIRS})
  get_filename_component(version ${dir} NAME)
  string(REPLACE "." "" tag ${version})
  if(EXISTS ${dir}/SKIPPED)
    file(READ ${dir}/SKIPPED reason)
    string(STRIP "${reason}" reason)
    message(STATUS "Blender ${version} (bpy) tests skipped: ${reason}")
    add_test(NAME blender${tag}_skipped
      COMMAND sh -c "echo \"Blender ${version} skipped: $1\"; [ \"\$SKINKIT_REQUIRE_BLENDERS\" = 1 ] && exit 1; exit 77"
              sh "${reason}")
    set_tests_properties(blender${tag}_skipped PROPERTIES LABELS "blender;blender-${version}"
      SKIP_RETURN_CODE 77)
  elseif(EXISTS ${dir}/bin/python)
    message(STATUS "Blender ${version} (bpy) tests: ${dir}")
    foreach(script ${SKINKIT_BLENDER_TESTS})
      get_filename_component(name ${script} NAME_WE)
      add_test(NAME blender${tag}_${name}
        COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/blender/run_blender_test.sh bpy:${dir}/bin/python
                ${CMAKE_BINARY_DIR} ${script})
      set_tests_properties(blender${tag}_${name} PROPERTIES LABELS "blender;blender-${version}"
        TIMEOUT 600 SKIP_RETURN_CODE 77)
    endforeach()
  endif()
endforeach()

# UI tests: the real Blender window under Xvfb with Mesa's software OpenGL.
find_program(SKINKIT_XVFB_RUN xvfb-run)
if(SKINKIT_XVFB_RUN)
  add_test(NAME ui_viewport_live
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/ui/run_ui_test.sh ${SKINKIT_BLENDER} ${CMAKE_BINARY_DIR}
            ${CMAKE_SOURCE_DIR}/blend_fixtures/01_bend_tube.blend
            ${CMAKE_CURRENT_SOURCE_DIR}/ui/test_viewport_live.py)
  set_tests_properties(ui_viewport_live PROPERTIES LABELS ui TIMEOUT 400)
  add_test(NAME ui_compare
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/ui/run_ui_test.sh ${SKINKIT_BLENDER} ${CMAKE_BINARY_DIR}
            ${CMAKE_SOURCE_DIR}/blend_fixtures/02_twist_forearm.blend
            ${CMAKE_CURRENT_SOURCE_DIR}/ui/test_compare_ui.py)
  set_tests_properties(ui_compare PROPERTIES LABELS ui TIMEOUT 400)
  add_test(NAME ui_panel_fit
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/ui/run_ui_test.sh ${SKINKIT_BLENDER} ${CMAKE_BINARY_DIR}
            ${CMAKE_SOURCE_DIR}/blend_fixtures/02_twist_forearm.blend
            ${CMAKE_CURRENT_SOURCE_DIR}/ui/test_panel_fit.py)
  set_tests_properties(ui_panel_fit PROPERTIES LABELS ui TIMEOUT 400)
else()
  message(STATUS "xvfb-run not found: UI tests not registered")
endif()

# The Flamenco job type on a real Flamenco Manager and Worker on 127.0.0.1
# (tests/farm/test_flamenco.py): skipped, with the reason, where the Flamenco
# binaries are absent (SKINKIT_FLAMENCO_DIR, default ../shared/tools/flamenco
# next to the checkout).
add_test(NAME farm_flamenco
  COMMAND ${SKINKIT_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/farm/test_flamenco.py ${CMAKE_BINARY_DIR}
  WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
set_tests_properties(farm_flamenco PROPERTIES LABELS farm SKIP_RETURN_CODE 77 TIMEOUT 900
  ENVIRONMENT "BLENDER=${SKINKIT_BLENDER};PYTHONDONTWRITEBYTECODE=1")
