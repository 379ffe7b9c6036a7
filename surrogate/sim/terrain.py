"""Wheel-terrain contact geometry in the vertical plane (pure functions).

The terrain is flat ground z = 0 with a rectangular bar [x0, x1] x [0, h].
A wheel is a circle; its contact features are the ground before and after
the bar, the bar's front face, top face and back face (straight segments)
and the two top corners (points). Each feature gives at most one contact:
the distance from the wheel centre to the feature and the outward normal.
"""

from __future__ import annotations

import math

from surrogate.sim._jit import compiled

__all__ = ["contacts", "GROUND", "FRONT_FACE", "FRONT_CORNER", "TOP", "BACK_CORNER", "BACK_FACE"]

GROUND, FRONT_FACE, FRONT_CORNER, TOP, BACK_CORNER, BACK_FACE = range(6)
OBSTACLE_FEATURES = frozenset({FRONT_FACE, FRONT_CORNER, TOP, BACK_CORNER, BACK_FACE})


def contacts(cx: float, cz: float, r: float, x0: float, x1: float, h: float) -> list:
    """Contacts of a wheel of radius ``r`` centred at (cx, cz).

    Returns
    -------
    list of (feature, dist, nx, nz)
        ``dist`` < ``r`` for each; (nx, nz) is the unit normal from the
        terrain towards the wheel centre.

    Examples
    --------
    >>> contacts(0.0, 0.07, 0.0745, 1.0, 2.0, 0.02)
    [(0, 0.07, 0.0, 1.0)]
    """
    return list(terrain_contacts(float(cx), float(cz), float(r), float(x0), float(x1),
                                 float(h)))


@compiled
def terrain_contacts(cx, cz, r, x0, x1, h):
    """:func:`contacts` compiled, for floats (the simulator's inner loop calls it)."""
    out = []
    if h <= 0.0:
        if cz < r:
            out.append((GROUND, cz, 0.0, 1.0))
        return out
    if cx < x0:
        if cz < r:
            out.append((GROUND, cz, 0.0, 1.0))
        if cz <= h:
            dist = x0 - cx
            if dist < r:
                out.append((FRONT_FACE, dist, -1.0, 0.0))
        else:
            dx, dz = cx - x0, cz - h
            dist = math.hypot(dx, dz)
            if dist < r:
                out.append((FRONT_CORNER, dist, dx / dist, dz / dist))
    elif cx <= x1:
        dist = cz - h
        if dist < r:
            out.append((TOP, dist, 0.0, 1.0))
    else:
        if cz < r:
            out.append((GROUND, cz, 0.0, 1.0))
        if cz <= h:
            dist = cx - x1
            if dist < r:
                out.append((BACK_FACE, dist, 1.0, 0.0))
        else:
            dx, dz = cx - x1, cz - h
            dist = math.hypot(dx, dz)
            if dist < r:
                out.append((BACK_CORNER, dist, dx / dist, dz / dist))
    return out
