// SPDX-License-Identifier: GPL-3.0-or-later
// Shared by the C ABI's translation units (not installed, not exported): the
// thread-local error message lives in skinkit_c.cpp.
#pragma once

#include <cstdint>

// Records message as this thread's skinkit_last_error() and returns status.
// Never throws.
int32_t skinkit_capi_fail(int32_t status, const char* message) noexcept;
// Clears this thread's message (after a successful call).
void skinkit_capi_clear() noexcept;
