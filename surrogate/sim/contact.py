"""Contact force laws of the paper (equation 1) in SI units, as pure functions.

The paper's Table 1 gives Adams' millimetre units; :class:`ContactLaw` turns
them into SI once: k [N/mm^e] -> k * 1000**e [N/m^e], c_max [Ns/mm] -> x1000
[N s/m], d [mm] -> /1000 [m], velocities [mm/s] -> /1000 [m/s].
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

from surrogate.sim.config import ContactConfig

__all__ = [
    "adams_step", "adams_step_slope", "impact_force", "friction_coefficient", "friction_slope",
    "ContactLaw",
]


def adams_step(x: float, x0: float, h0: float, x1: float, h1: float) -> float:
    """Adams' cubic STEP: ``h0`` below ``x0``, ``h1`` above ``x1``, C1 in between.

    Examples
    --------
    >>> adams_step(0.5, 0.0, 0.0, 1.0, 1.0)
    0.5
    >>> adams_step(2.0, 0.0, 0.0, 1.0, 3.0)
    3.0
    """
    if x <= x0:
        return h0
    if x >= x1:
        return h1
    d = (x - x0) / (x1 - x0)
    return h0 + (h1 - h0) * d * d * (3.0 - 2.0 * d)


def impact_force(
    x: float, xdot: float, x1: float, k: float, e: float, cmax: float, d: float
) -> float:
    """Adams IMPACT normal force (never negative), SI units.

    Parameters
    ----------
    x, xdot : float
        Distance coordinate and its rate (m, m/s); contact when ``x < x1``.
    x1 : float
        Free distance (for a wheel: its radius), m.
    k, e, cmax, d : float
        Stiffness (N/m^e), exponent, maximum damping (N s/m), penetration at
        which damping reaches ``cmax`` (m).

    Examples
    --------
    >>> round(impact_force(0.0745 - 1e-4, 0.0, 0.0745, 1.995e6, 1.1, 1e4, 1e-5), 4)
    79.4224
    """
    if x >= x1:
        return 0.0
    f = k * (x1 - x) ** e - adams_step(x, x1 - d, cmax, x1, 0.0) * xdot
    return f if f > 0.0 else 0.0


def adams_step_slope(x: float, x0: float, h0: float, x1: float, h1: float) -> float:
    """Derivative of :func:`adams_step` with respect to ``x``."""
    if x <= x0 or x >= x1:
        return 0.0
    d = (x - x0) / (x1 - x0)
    return (h1 - h0) * 6.0 * d * (1.0 - d) / (x1 - x0)


def friction_coefficient(v: float, mu_s: float, mu_d: float, vs: float, vd: float) -> float:
    """Adams contact friction coefficient for slip velocity ``v`` (signed, opposes slip).

    Examples
    --------
    >>> friction_coefficient(0.0, 1.0, 0.95, 1.5, 4.0)
    0.0
    >>> friction_coefficient(5.0, 1.0, 0.95, 1.5, 4.0)
    -0.95
    """
    a = abs(v)
    if a <= vs:
        return adams_step(v, -vs, mu_s, vs, -mu_s)
    sign = 1.0 if v > 0 else -1.0
    if a < vd:
        return -adams_step(a, vs, mu_s, vd, mu_d) * sign
    return -mu_d * sign


def friction_slope(v: float, mu_s: float, mu_d: float, vs: float, vd: float) -> float:
    """Derivative of :func:`friction_coefficient` with respect to ``v``."""
    a = abs(v)
    if a <= vs:
        return adams_step_slope(v, -vs, mu_s, vs, -mu_s)
    if a < vd:
        return -adams_step_slope(a, vs, mu_s, vd, mu_d)
    return 0.0


@dataclass(frozen=True)
class ContactLaw:
    """IMPACT + friction parameters in SI, built from a :class:`ContactConfig`."""

    k: float
    e: float
    cmax: float
    d: float
    mu_s: float
    mu_d: float
    vs: float
    vd: float

    @classmethod
    def from_config(cls, c: ContactConfig) -> ContactLaw:
        return cls(
            k=c.stiffness_n_mm * 1000.0**c.exponent,
            e=c.exponent,
            cmax=c.damping_ns_mm * 1000.0,
            d=c.penetration_mm / 1000.0,
            mu_s=c.mu_static,
            mu_d=c.mu_dynamic,
            vs=c.stiction_velocity_mm_s / 1000.0,
            vd=c.friction_velocity_mm_s / 1000.0,
        )

    @cached_property
    def params(self) -> tuple[float, ...]:
        """``(k, e, cmax, d, mu_s, mu_d, vs, vd)``, as the compiled contact solve takes them."""
        return tuple(float(x) for x in (self.k, self.e, self.cmax, self.d, self.mu_s,
                                         self.mu_d, self.vs, self.vd))

    def normal(self, dist: float, dist_rate: float, radius: float) -> float:
        """Normal force for a wheel centre at ``dist`` from a contact feature."""
        return impact_force(dist, dist_rate, radius, self.k, self.e, self.cmax, self.d)

    def mu(self, slip: float) -> float:
        """Friction coefficient at slip velocity ``slip`` (m/s)."""
        return friction_coefficient(slip, self.mu_s, self.mu_d, self.vs, self.vd)

    def damping(self, dist: float, radius: float) -> float:
        """Damping coefficient STEP(x, x1 - d, c_max, x1, 0) of the IMPACT law (N s/m)."""
        return adams_step(dist, radius - self.d, self.cmax, radius, 0.0)

    def mu_slope(self, slip: float) -> float:
        """d mu / d slip (s/m)."""
        return friction_slope(slip, self.mu_s, self.mu_d, self.vs, self.vd)

    def static_penetration_m(self, load_n: float) -> float:
        """Penetration at rest under ``load_n``: (W/k)^(1/e)."""
        return (load_n / self.k) ** (1.0 / self.e) if load_n > 0 else 0.0


