// SPDX-License-Identifier: GPL-3.0-or-later
// The skinning loops built for AVX-512 (x86-64-v4: Skylake-X, Zen 4 and later).
#define SKINKIT_ISA_NS isa_avx512
#include "skinning_kernels.inl"
