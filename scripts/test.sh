#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Every test: set up and build, then ctest (C++ unit tests, plain-Python tests,
# Blender background tests). Extra arguments go to ctest, e.g. -L cpp.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
ctest --test-dir build --output-on-failure -j"$(nproc)" "$@"
