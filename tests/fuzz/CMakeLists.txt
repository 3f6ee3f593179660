# SPDX-License-Identifier: GPL-3.0-or-later
# Fuzz targets of the C ABI (README.md here lists which covers what). Each is
# one LLVMFuzzerTestOneInput; linked either to libFuzzer (SKINKIT_FUZZ, clang,
# scripts/harden.sh) or to replay_main.cpp, which runs it over files. Either
# way ctest replays corpus/<target> and regressions/<target>, so every input
# that once broke the library stays a test.

# FuzzedDataProvider.h is clang's (Debian: libclang-rt-14-dev), header-only
# and plain C++, so g++ builds the targets too: copied alone into the build
# tree, since the rest of clang's resource folder (stddef.h, ...) is not for
# g++.
file(GLOB SKINKIT_FDP_CANDIDATES
  /usr/lib/llvm-*/lib/clang/*/include/fuzzer/FuzzedDataProvider.h)
list(SORT SKINKIT_FDP_CANDIDATES ORDER DESCENDING)
set(SKINKIT_FDP_HEADER "" CACHE FILEPATH "clang's fuzzer/FuzzedDataProvider.h (empty: look in /usr/lib/llvm-*)")
set(header ${SKINKIT_FDP_HEADER})
if(NOT header AND SKINKIT_FDP_CANDIDATES)
  list(GET SKINKIT_FDP_CANDIDATES 0 header)
endif()
if(NOT header OR NOT EXISTS ${header})
  if(SKINKIT_FUZZ)
    message(FATAL_ERROR "fuzzer/FuzzedDataProvider.h not found (install libclang-rt-14-dev)")
  endif()
  message(WARNING "fuzzer/FuzzedDataProvider.h not found (install libclang-rt-14-dev): "
                  "the fuzz targets and their replay tests are not built")
  return()
endif()
configure_file(${header} ${CMAKE_CURRENT_BINARY_DIR}/include/fuzzer/FuzzedDataProvider.h COPYONLY)

function(skinkit_fuzz_target name)
  add_executable(${name} ${name}.cpp)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
    ${CMAKE_SOURCE_DIR}/cpp/capi)
  # -isystem: the header is not ours to warn about.
  target_include_directories(${name} SYSTEM PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/include)
  target_compile_options(${name} PRIVATE -Wall -Wextra)
  target_link_libraries(${name} PRIVATE ${ARGN} Threads::Threads)
  set(inputs ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name} ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
  if(SKINKIT_FUZZ)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
    # -runs=0: run what is there once, add nothing to those folders.
    add_test(NAME fuzz_replay_${name} COMMAND ${name} -runs=0 ${inputs})
  else()
    target_sources(${name} PRIVATE replay_main.cpp)
    add_test(NAME fuzz_replay_${name} COMMAND ${name} ${inputs})
  endif()
  set_tests_properties(fuzz_replay_${name} PROPERTIES LABELS "cpp;fuzz-regression" TIMEOUT 300)
endfunction()

skinkit_fuzz_target(fuzz_skin_create skinkit)
skinkit_fuzz_target(fuzz_skin_ops skinkit)
skinkit_fuzz_target(fuzz_auto_weights skinkit)
skinkit_fuzz_target(fuzz_math skinkit)
skinkit_fuzz_target(fuzz_ik skinkit)
if(TARGET skinkit_osd)
  skinkit_fuzz_target(fuzz_osd skinkit_osd)
  target_include_directories(fuzz_osd PRIVATE ${CMAKE_SOURCE_DIR}/cpp/osd)
endif()
