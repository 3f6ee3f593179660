# SPDX-License-Identifier: GPL-3.0-or-later
"""The one error type whose message reaches the user."""


class UserError(Exception):
    """A problem the user can fix; the message says what and how. Operators
    report it, the live deformer shows it in the SkinKit panel, the bake
    command line prints it. Anything else that escapes is a SkinKit bug."""
