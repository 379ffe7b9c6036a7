"""Online event detection: the crossing's instants and when a run has ended.

The instants (paper section 2.1, made precise):

- ``t1``: first contact of a front wheel with the obstacle.
- ``t2_contact``: first instant after t1 at which a rear wheel touches the
  obstacle or its centre passes the obstacle's front face.
- ``t2``: the end of the rear wheel's collision, the start of the ballistic
  phase: the first instant from ``t2_contact`` on from which the normal force
  between the rear wheel and the obstacle's front face or front corner stays
  zero for at least ``collision_gap_s`` (1 ms): the wheel has bounced off, or
  its centre has passed onto the top; a momentary release within the collision
  does not end it. A rear wheel that passes over without touching the edge has
  ``t2 = t2_contact``.
- flight: an interval with no wheel-terrain contact, lasting at least
  ``min_flight_s`` and ending after t2; ``landing`` is the first terrain contact
  (by a wheel or the chassis) after the first flight.

The run ends once the vehicle has settled (after t2, past the obstacle's front
face, on the terrain, the magnitudes of pitch rate and vertical speed below their settle
thresholds for ``settle_s``), when the chassis strikes the terrain, when it has
come to rest after t1 (chassis, suspension, wheel speeds and torque unchanged for
``rest_s``: stuck against the obstacle, a state that cannot change any more), or at
``max_time_s``. :mod:`surrogate.sim.metrics` recomputes every instant from the
recorded trajectory; this tracker only decides when to stop.
"""

from __future__ import annotations

import math

import numpy as np

from surrogate.sim._jit import compiled

__all__ = ["CrossingEvents", "update_events", "EV_T1", "EV_T2", "EV_CONTINUE", "EV_STRIKE",
           "EV_SETTLED"]

# slots of CrossingEvents.state (NaN: not yet), then the constants
EV_T1, EV_T2C, EV_T2, EV_AIR, EV_TAKEOFF, EV_LANDING, EV_SETTLE, EV_ZERO = range(8)
_X0, _GAP, _MIN_FLIGHT, _SETTLE_S, _SETTLE_RATE, _SETTLE_VZ = range(8, 14)
#: what :func:`update_events` returns: go on, the chassis struck, the vehicle settled
EV_CONTINUE, EV_STRIKE, EV_SETTLED = 0, 1, 2


class CrossingEvents:
    """Tracks the crossing's instants step by step and says when the run is over.

    The instants live in :attr:`state` (NaN until they happen), which the compiled
    step (:func:`update_events`) updates in place.
    """

    __slots__ = ("state", "stop_reason", "rest_s", "rest_since", "rest_ref")

    def __init__(self, solver, x0_m: float):
        self.state = np.full(14, np.nan)
        self.state[8:] = (x0_m, solver.collision_gap_s, solver.min_flight_s, solver.settle_s,
                          solver.settle_pitch_rate_rad_s, solver.settle_vertical_speed_m_s)
        self.stop_reason = ""
        self.rest_s = solver.rest_s
        self.rest_since = self.rest_ref = None

    def _get(self, k):
        x = float(self.state[k])
        return None if math.isnan(x) else x

    t1 = property(lambda self: self._get(EV_T1), doc="First front contact (s) or None.")
    t2_contact = property(lambda self: self._get(EV_T2C), doc="t2_contact (s) or None.")
    t2 = property(lambda self: self._get(EV_T2), doc="t2 (s) or None.")
    landing = property(lambda self: self._get(EV_LANDING), doc="Landing (s) or None.")

    def at_rest(self, t, velocities, wheel_speeds_tau) -> bool:
        """Whether the run has been at rest for ``rest_s``; call once per step.

        ``velocities``: the chassis and suspension velocities (m/s, rad/s), at rest
        when all are below 1e-3; ``wheel_speeds_tau``: the wheel speeds (rad/s) and
        the torque (N m), at rest when none has moved by more than 1e-3 since the
        rest began. A step whose velocities are not all below 1e-3 changes nothing
        unless a rest has begun.
        """
        if self.t1 is None:
            return False
        still = max(map(abs, velocities)) < 1e-3
        if still and self.rest_ref is not None:
            ref = self.rest_ref
            still = all(abs(a - b) < 1e-3 for a, b in zip(wheel_speeds_tau, ref, strict=True))
            if still and t - self.rest_since >= self.rest_s:
                self.stop_reason = (f"at rest against the obstacle since "
                                    f"t={self.rest_since:.4f} s")
                return True
        if not still:
            self.rest_since = self.rest_ref = None
        elif self.rest_ref is None:
            self.rest_since, self.rest_ref = t, tuple(wheel_speeds_tau)
        return False

    def update(self, t, front_touch, rear_touch, rear_edge, crx, airborne, strike, thd, vz):
        """Record the sample at time ``t``; return True when the run should end.

        ``rear_edge``: the rear wheel is pressed on the obstacle's front edge.
        """
        code = update_events(self.state, float(t), bool(front_touch), bool(rear_touch),
                             bool(rear_edge), float(crx), bool(airborne), bool(strike),
                             float(thd), float(vz))
        if code == EV_STRIKE:
            self.stop_reason = f"chassis struck the terrain at t={t:.4f} s"
        return code != EV_CONTINUE


@compiled
def update_events(ev, t, front_touch, rear_touch, rear_edge, crx, airborne, strike, thd, vz):
    """:meth:`CrossingEvents.update` on its ``state``; returns ``EV_CONTINUE``,
    ``EV_STRIKE`` or ``EV_SETTLED``."""
    nan = math.isnan
    x0 = ev[_X0]
    if nan(ev[EV_T1]):
        if front_touch:
            ev[EV_T1] = t
    elif nan(ev[EV_T2C]):
        if rear_touch or crx >= x0:
            ev[EV_T2C] = t
    if not nan(ev[EV_T2C]) and nan(ev[EV_T2]):
        if rear_edge:
            ev[EV_ZERO] = np.nan
        else:
            if nan(ev[EV_ZERO]):
                ev[EV_ZERO] = t
            if t - ev[EV_ZERO] >= ev[_GAP]:
                ev[EV_T2] = ev[EV_ZERO]
    if airborne:
        if nan(ev[EV_AIR]):
            ev[EV_AIR] = t
    else:
        if (nan(ev[EV_TAKEOFF]) and not nan(ev[EV_AIR]) and not nan(ev[EV_T2])
                and t - ev[EV_AIR] >= ev[_MIN_FLIGHT]):
            ev[EV_TAKEOFF], ev[EV_LANDING] = ev[EV_AIR], t
        ev[EV_AIR] = np.nan
    if strike:
        return EV_STRIKE
    if airborne or nan(ev[EV_T2]) or crx <= x0:
        ev[EV_SETTLE] = np.nan
        return EV_CONTINUE
    if abs(thd) < ev[_SETTLE_RATE] and abs(vz) < ev[_SETTLE_VZ]:
        if nan(ev[EV_SETTLE]):
            ev[EV_SETTLE] = t
        elif t - ev[EV_SETTLE] >= ev[_SETTLE_S]:
            return EV_SETTLED
    else:
        ev[EV_SETTLE] = np.nan
    return EV_CONTINUE
