"""The step-size policy: fine steps through impacts, coarse steps on open ground.

Steps are whole numbers of ticks of ``time_step_s / impact_substeps``:

- **impact** (1 tick): a wheel touches or is about to touch a terrain feature
  (the obstacle's faces and corners, its top, the ground) towards which it moves
  faster than ``impact_speed_m_s``: the first instants of a collision or a
  landing, where the contact damping (1e4 N s/m on a 0.3 kg wheel, time
  constant 30 us) acts on a 15 m/s approach; while a front wheel pressed on
  the obstacle's edge shortens the suspension faster than ``impact_speed_m_s``
  (the collision that CDWO measures: 1-15 ms); and for the first
  ``collision_impact_s`` of each collision with the obstacle's front edge
  (after it, at most ``collision_late_ticks`` ticks until ``collision_fine_s``
  from its start, while the wheel is pressed on the edge: the instants that end
  CDWO and t2; :mod:`surrogate.sim.stepforces` applies that cap);
- **flight** (``impact_substeps * flight_step_multiple`` ticks): no terrain
  feature within reach of any wheel;
- **ground** (``impact_substeps * ground_step_multiple`` ticks): every wheel
  rolls on flat ground with no obstacle feature within reach, in the run-in
  (the front wheel more than ``ground_run_up_m`` before the obstacle) or after
  t2 (the run-out after the landing);
- **base** (``impact_substeps`` ticks, ``time_step_s``): everything else
  (rolling on the obstacle's top, climbing its edge, the approach to it).

"About to touch" looks two steps ahead at the wheel's speed.
"""

from __future__ import annotations

from numba import types
from numba.typed import List

from surrogate.sim._jit import compiled
from surrogate.sim.terrain import GROUND

__all__ = ["StepPolicy", "choose_ticks"]

_FEATURE = types.Tuple((types.int64, types.float64, types.float64, types.float64))


class StepPolicy:
    """Chooses the next step (in ticks) from the terrain features near the wheels."""

    __slots__ = ("tick_s", "fine", "base", "ground", "flight", "v_imp", "la_imp", "la_flight",
                 "margin")

    def __init__(self, solver):
        n = solver.impact_substeps
        self.tick_s = solver.time_step_s / n
        self.fine, self.base, self.flight = 1, n, n * solver.flight_step_multiple
        self.ground = n * solver.ground_step_multiple
        self.v_imp = solver.impact_speed_m_s
        self.la_imp = 2.0 * solver.time_step_s
        self.la_flight = 2.0 * solver.time_step_s * solver.flight_step_multiple
        self.margin = 1e-4

    def reach_m(self, speed_m_s: float) -> float:
        """Radius beyond the wheel within which features are looked at."""
        return self.la_flight * speed_m_s + 10.0 * self.margin

    @property
    def params(self) -> tuple:
        """``(fine, base, ground, flight, v_imp, la_imp, la_flight, margin)``, as
        :func:`choose_ticks` takes them."""
        return (int(self.fine), int(self.base), int(self.ground), int(self.flight),
                float(self.v_imp), float(self.la_imp), float(self.la_flight), float(self.margin))

    def ticks(self, r, wheels, shortening_m_s: float = 0.0, collision: bool = False,
              open_ground: bool = False) -> int:
        """Ticks of the next step.

        ``wheels`` is ``((features, vx, vz, speed), (features, vx, vz, speed))`` for the
        front and the rear wheel; ``shortening_m_s`` the rate at which the front
        suspension shortens while its wheel is on the obstacle's edge (0 otherwise);
        ``collision`` whether a wheel is in the first part of its collision with the
        obstacle's edge; ``open_ground`` whether the vehicle is in its run-in or past t2
        (the ground step applies only then).
        """
        (ff, vxf, vzf, sf), (fr, vxr, vzr, sr) = wheels
        return choose_ticks(self.params, float(r), _features(ff), float(vxf), float(vzf),
                            float(sf), _features(fr), float(vxr), float(vzr), float(sr),
                            float(shortening_m_s), bool(collision), bool(open_ground))


def _features(features):
    # a typed list, so that a wheel with no feature near it (an empty list) is typed too
    out = List.empty_list(_FEATURE)
    for feat, dist, nx, nz in features:
        out.append((int(feat), float(dist), float(nx), float(nz)))
    return out


@compiled
def _wheel_ticks(p, r, features, vx, vz, speed):
    # (fine?, near?, near an obstacle feature?) for one wheel
    v_imp, la_imp, la_flight, margin = p[4], p[5], p[6], p[7]
    imp = r + la_imp * speed + margin
    far = r + la_flight * speed + 10.0 * margin
    near = obstacle = False
    for feat, dist, nx, nz in features:
        if dist < imp and -(nx * vx + nz * vz) > v_imp:
            return True, near, obstacle
        if dist < far:
            near = True
            if feat != GROUND:
                obstacle = True
    return False, near, obstacle


@compiled
def choose_ticks(p, r, feat_f, vxf, vzf, sf, feat_r, vxr, vzr, sr, shortening_m_s, collision,
                 open_ground):
    """:meth:`StepPolicy.ticks` compiled; ``p`` is :attr:`StepPolicy.params`."""
    fine, base, ground, flight = p[0], p[1], p[2], p[3]
    if collision or shortening_m_s > p[4]:
        return fine
    hit, near_f, obst_f = _wheel_ticks(p, r, feat_f, vxf, vzf, sf)
    if hit:
        return fine
    hit, near_r, obst_r = _wheel_ticks(p, r, feat_r, vxr, vzr, sr)
    if hit:
        return fine
    if not (near_f or near_r):
        return flight
    return ground if open_ground and not (obst_f or obst_r) else base
