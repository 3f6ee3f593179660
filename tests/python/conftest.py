# SPDX-License-Identifier: GPL-3.0-or-later
"""Puts the built add-on folder (build/addons, or $SKINKIT_ADDONS_DIR) on
sys.path so `import skinkit.core` loads the staged package and its library."""

import os
import sys

_HERE = os.path.dirname(os.path.abspath(__file__))
ADDONS = os.environ.get("SKINKIT_ADDONS_DIR",
                        os.path.join(_HERE, "..", "..", "build", "addons"))
sys.path.insert(0, os.path.abspath(ADDONS))
