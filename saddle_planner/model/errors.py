"""
The one type of an error in what a person gave: an argument, a file, a field of a file.

Every layer's input errors derive from `InputError` (subject, gait, profile, parameter file,
gait-lab trial, norms, animation, URDF, the `gait` command line), so that a tool can tell "your
input cannot be used" (one line naming what and why, exit status 2) from a fault of this package
(anything else: exit status 1 with the traceback). It is a ValueError, as each of them was.
"""


class InputError(ValueError):
    """Input that cannot be honoured; the message names it, what is wrong and what is allowed."""
