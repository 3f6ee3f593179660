# SPDX-License-Identifier: GPL-3.0-or-later
cmake_minimum_required(VERSION 3.18)
project(SkinKit VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SKINKIT_BUILD_TESTS "Build and register the tests" ON)
option(SKINKIT_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(SKINKIT_STAGE_ADDON "Stage the add-on into build/addons and build/skinkit.zip" ON)
# Hardening builds (scripts/harden.sh): sanitizers as -fsanitize takes them,
# for example "address,undefined" or "thread", on everything built here (the
# core, the C ABI libraries, the tests); SKINKIT_FUZZ makes tests/fuzz
# libFuzzer programs (clang) instead of replay programs.
set(SKINKIT_SANITIZE "" CACHE STRING "Sanitizers for every target: address,undefined or thread (empty: none)")
option(SKINKIT_FUZZ "Build tests/fuzz with libFuzzer (clang only)" OFF)
set(SKINKIT_BLENDER "blender" CACHE STRING "Blender executable the Blender tests run")
set(SKINKIT_PYTHON "/usr/bin/python3" CACHE STRING "Python (with numpy, pytest) for the plain-Python tests")

find_package(glm REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)

if(SKINKIT_SANITIZE)
  # -O1 -g: readable reports at a usable speed; the first report ends the
  # program, so that a test or a fuzz run cannot pass over one.
  add_compile_options(-fsanitize=${SKINKIT_SANITIZE} -fno-sanitize-recover=all
                      -fno-omit-frame-pointer -O1 -g)
  add_link_options(-fsanitize=${SKINKIT_SANITIZE})
  message(STATUS "Sanitizers: ${SKINKIT_SANITIZE}")
endif()
if(SKINKIT_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "SKINKIT_FUZZ needs clang (libFuzzer), e.g. -DCMAKE_CXX_COMPILER=clang++-14")
  endif()
  # Coverage feedback from the libraries too, not only the fuzz programs.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
# The shipped libraries link their C++ runtime statically and refuse
# undefined symbols. Not in instrumented builds: the sanitizer runtimes live
# in the executable (so a library has undefined __asan_*, __tsan_* and
# __sanitizer_cov_* symbols), and a private libstdc++ would keep its
# allocations and locks away from them.
if(SKINKIT_SANITIZE OR SKINKIT_FUZZ)
  set(SKINKIT_SHARED_LINK_OPTIONS "")
else()
  set(SKINKIT_SHARED_LINK_OPTIONS -static-libstdc++ -static-libgcc -Wl,--no-undefined)
endif()

# --- C++ core (static, private) -------------------------------------------
add_library(skinkit_core STATIC
  cpp/src/skeleton.cpp
  cpp/src/influences.cpp
  cpp/src/dual_quaternion.cpp
  cpp/src/skinning.cpp
  cpp/src/skinning_avx2.cpp
  cpp/src/skinning_avx512.cpp
  cpp/src/parallel.cpp
  cpp/src/cor.cpp
  cpp/src/ik.cpp
  cpp/src/auto_weights.cpp
  cpp/src/deltas.cpp
  cpp/src/bound_skin.cpp)
target_include_directories(skinkit_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/cpp/include)
target_link_libraries(skinkit_core PUBLIC glm::glm PRIVATE Eigen3::Eigen)
target_compile_options(skinkit_core PRIVATE -Wall -Wextra -Wno-psabi -fvisibility=hidden)
# Portable x86-64 baseline: no -march=native in what we ship. The skinning
# loops are also built for AVX2+FMA and AVX-512 and chosen at run time
# (cpp/src/skinning.cpp); only those two files get the wider instruction sets.
set_source_files_properties(cpp/src/skinning_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma")
set_source_files_properties(cpp/src/skinning_avx512.cpp PROPERTIES COMPILE_OPTIONS "-march=x86-64-v4;-mtune=generic")
find_package(Threads REQUIRED)
target_link_libraries(skinkit_core PUBLIC Threads::Threads)

# --- C ABI (the shared library the add-on loads) ---------------------------
add_library(skinkit SHARED cpp/capi/skinkit_c.cpp
  cpp/capi/skinkit_ik.cpp)
target_include_directories(skinkit PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/cpp/capi)
target_link_libraries(skinkit PRIVATE skinkit_core)
target_compile_options(skinkit PRIVATE -Wall -Wextra -fvisibility=hidden)
set_target_properties(skinkit PROPERTIES
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)
# Blender ships its own runtime; link ours statically so the library loads
# into any Blender on any x86-64 Linux without a matching libstdc++.
target_link_options(skinkit PRIVATE ${SKINKIT_SHARED_LINK_OPTIONS})

# --- Subdivision (optional): libskinkit_osd.so over OpenSubdiv --------------
# Its own library, so the main one keeps no runtime dependency; the add-on
# loads it only to subdivide, and says so clearly when it is missing.
find_path(SKINKIT_OSD_INCLUDE opensubdiv/far/topologyRefiner.h)
find_library(SKINKIT_OSD_CPU osdCPU)
set(SKINKIT_EXTRA_LIBRARIES "")
if(SKINKIT_OSD_INCLUDE AND SKINKIT_OSD_CPU)
  add_library(skinkit_osd SHARED cpp/osd/skinkit_osd.cpp)
  target_include_directories(skinkit_osd PRIVATE ${SKINKIT_OSD_INCLUDE} ${CMAKE_CURRENT_SOURCE_DIR}/cpp/osd)
  target_link_libraries(skinkit_osd PRIVATE skinkit_core ${SKINKIT_OSD_CPU})
  target_compile_options(skinkit_osd PRIVATE -Wall -Wextra -fvisibility=hidden)
  set_target_properties(skinkit_osd PROPERTIES CXX_VISIBILITY_PRESET hidden)
  target_link_options(skinkit_osd PRIVATE ${SKINKIT_SHARED_LINK_OPTIONS})
  set(SKINKIT_EXTRA_LIBRARIES $<TARGET_FILE:skinkit_osd>)
  message(STATUS "OpenSubdiv found: building libskinkit_osd")
else()
  message(STATUS "OpenSubdiv (libosd-dev) not found: no subdivision library")
endif()

# --- Add-on package: build/addons/skinkit and build/skinkit.zip -------------
# build/addons is a Blender "scripts/addons" folder: tests run Blender with
# BLENDER_USER_SCRIPTS=build, and plain Python imports skinkit from it.
# scripts/harden.sh turns it off: its instrumented libraries are for the C++
# tests, Python could not load them without the sanitizer runtime.
if(SKINKIT_STAGE_ADDON)
  file(GLOB_RECURSE SKINKIT_ADDON_FILES CONFIGURE_DEPENDS
    ${CMAKE_CURRENT_SOURCE_DIR}/addon/skinkit/*.py
    ${CMAKE_CURRENT_SOURCE_DIR}/addon/skinkit/*.toml)
  set(SKINKIT_ADDON_DIR ${CMAKE_BINARY_DIR}/addons/skinkit)
  set(SKINKIT_ZIP ${CMAKE_BINARY_DIR}/skinkit.zip)
  add_custom_command(
    OUTPUT ${SKINKIT_ZIP}
    COMMAND ${CMAKE_COMMAND}
      -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/addon/skinkit
      -DADDON_DIR=${SKINKIT_ADDON_DIR}
      -DLIBRARY=$<TARGET_FILE:skinkit>
      "-DEXTRA_LIBRARIES=${SKINKIT_EXTRA_LIBRARIES}"
      -DZIP=${SKINKIT_ZIP}
      -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/stage_addon.cmake
    DEPENDS skinkit $<$<TARGET_EXISTS:skinkit_osd>:skinkit_osd> ${SKINKIT_ADDON_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/cmake/stage_addon.cmake
    COMMENT "Staging the add-on into ${SKINKIT_ADDON_DIR} and ${SKINKIT_ZIP}")
  add_custom_target(addon ALL DEPENDS ${SKINKIT_ZIP})
endif()

# --- Tests and benchmarks ---------------------------------------------------
if(SKINKIT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SKINKIT_BUILD_BENCHMARKS)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_subdirectory(benchmarks)
  else()
    message(STATUS "Google Benchmark not found: benchmarks not built")
  endif()
endif()
