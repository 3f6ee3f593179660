# SPDX-License-Identifier: GPL-3.0-or-later
add_executable(skinkit_bench bench_skinning.cpp)
target_link_libraries(skinkit_bench PRIVATE skinkit_core benchmark::benchmark)
add_executable(skinkit_bench_ik bench_ik.cpp)
target_link_libraries(skinkit_bench_ik PRIVATE skinkit skinkit_core benchmark::benchmark)
