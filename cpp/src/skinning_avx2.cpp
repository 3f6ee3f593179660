// SPDX-License-Identifier: GPL-3.0-or-later
// The skinning loops built for AVX2 + FMA (Haswell and later, Zen).
#define SKINKIT_ISA_NS isa_avx2
#include "skinning_kernels.inl"
