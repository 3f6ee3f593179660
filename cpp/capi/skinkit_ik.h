/* SPDX-License-Identifier: GPL-3.0-or-later
 * SkinKit C ABI, analytic IK part (two-bone IK, aim). Same rules as
 * skinkit_c.h: never throws, status codes, caller-owned buffers. */
#ifndef SKINKIT_IK_H
#define SKINKIT_IK_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#ifdef __cplusplus
}
#endif

#endif /* SKINKIT_IK_H */
