"""Angle wrapping on numpy arrays, for the evaluation, plotting and adapter code.

The numba core has its own scalar `hde_link.core.track.wrap_rad(a, period)`; this module
is for everything outside it (hde_link, its adapters and the SITL all import it).
"""

from __future__ import annotations

import math

import numpy as np


def wrap_rad_array(a: np.ndarray) -> np.ndarray:
    """Angles (rad) wrapped into [-pi, pi): `(a + pi) % (2 pi) - pi`, element by element.

    `np.angle(np.exp(1j * a))` gives the same up to rounding, but +pi where this gives -pi.
    """
    return (a + np.pi) % (2 * np.pi) - np.pi


def wrap_rad(a: float) -> float:
    """`wrap_rad_array` of one angle (rad): into [-pi, pi), so a live path wraps an exact
    half turn as the batch one does."""
    return (a + math.pi) % math.tau - math.pi
