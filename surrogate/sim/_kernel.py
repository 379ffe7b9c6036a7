"""The compiled inner loop of the contact solve (numba).

:func:`gauss_seidel` solves the implicit contact and damper forces of one step
(see :func:`surrogate.sim.forces.contact_forces`); :func:`solve_contact` is one
contact's exact scalar solve. Both are plain float arithmetic in the order the
equations are written, compiled once per version of the source (``surrogate.sim._jit``).
"""

from __future__ import annotations

from surrogate.sim._jit import compiled

__all__ = ["solve_contact", "gauss_seidel"]


@compiled
def _friction(v, mu_s, mu_d, vs, vd):
    # Adams contact friction (contact.friction_coefficient), STEP pieces inlined
    a = abs(v)
    if a <= vs:
        if v <= -vs:
            return mu_s
        if v >= vs:
            return -mu_s
        d = (v - (-vs)) / (vs - (-vs))
        return mu_s + (-mu_s - mu_s) * d * d * (3.0 - 2.0 * d)
    sign = 1.0 if v > 0 else -1.0
    if a < vd:
        d = (a - vs) / (vd - vs)
        return -(mu_s + (mu_d - mu_s) * d * d * (3.0 - 2.0 * d)) * sign
    return -mu_d * sign


@compiled
def _normal(m, spring, c, bn, ann, ant):
    den = 1.0 + c * (ann + ant * m)
    if den <= 1e-12:
        den = 1e-12
    fn = (spring - c * bn) / den
    return fn if fn > 0.0 else 0.0


@compiled
def _residual(m, spring, c, bn, bt, ann, ant, atn, att, mu_s, mu_d, vs, vd):
    fn = _normal(m, spring, c, bn, ann, ant)
    v = bt + (atn + att * m) * fn
    return m - _friction(v, mu_s, mu_d, vs, vd), fn


@compiled
def solve_contact(law, dist, r, bn, bt, ann, ant, atn, att):
    """Implicit forces (Fn, Ft) of one contact given the other contacts' forces.

    ``law`` is ``(k, e, cmax, d, mu_s, mu_d, vs, vd)`` in SI. Solves
    Fn = max(0, k pen^e - c(x) vn), Ft = mu(vt) Fn with vn = bn + ann Fn + ant Ft
    and vt = bt + atn Fn + att Ft. Writing Ft = m Fn, Fn is explicit in m and m
    solves m = mu(vt(m)) on [-mu_s, mu_s]: a scalar root that exists by
    continuity, found by Illinois (regula falsi) steps that never leave the bracket.
    """
    k, e, cmax, dpen, mu_s, mu_d, vs, vd = law
    pen = r - dist
    spring = k * pen**e if pen > 0.0 else 0.0
    # IMPACT damping STEP(dist, r - d, cmax, r, 0)
    x0 = r - dpen
    if dist <= x0:
        c = cmax
    elif dist >= r:
        c = 0.0
    else:
        s = (dist - x0) / (r - x0)
        c = cmax + (0.0 - cmax) * s * s * (3.0 - 2.0 * s)
    lo, hi = -mu_s, mu_s
    glo, _ = _residual(lo, spring, c, bn, bt, ann, ant, atn, att, mu_s, mu_d, vs, vd)
    ghi, _ = _residual(hi, spring, c, bn, bt, ann, ant, atn, att, mu_s, mu_d, vs, vd)
    if glo >= 0.0:
        fn = _normal(lo, spring, c, bn, ann, ant)
        return fn, lo * fn
    if ghi <= 0.0:
        fn = _normal(hi, spring, c, bn, ann, ant)
        return fn, hi * fn
    side = 0
    m = 0.0
    fn = 0.0
    for _ in range(100):
        m = (lo * ghi - hi * glo) / (ghi - glo)
        gm, fn = _residual(m, spring, c, bn, bt, ann, ant, atn, att, mu_s, mu_d, vs, vd)
        if abs(gm) <= 1e-12 or hi - lo <= 1e-14:
            break
        if gm > 0.0:
            hi, ghi = m, gm
            if side == 1:
                glo *= 0.5
            side = 1
        else:
            lo, glo = m, gm
            if side == -1:
                ghi *= 0.5
            side = -1
    return fn, m * fn


@compiled
def gauss_seidel(law, r, dists, A, v0, f, damper_c, tol, max_sweeps):
    """Block Gauss-Seidel sweeps over the contacts (exact per contact) and the
    linear damper row (the last), updating ``f`` in place; returns whether the
    largest change fell to ``tol`` times the largest normal force (at least 1)."""
    m = dists.shape[0]
    n = 2 * m + 1
    d = n - 1
    for _sweep in range(max_sweeps):
        change = 0.0
        scale = 1.0
        for i in range(m):
            a = 2 * i
            b = a + 1
            bn = v0[a]
            bt = v0[b]
            for j in range(n):
                if j != a and j != b:
                    bn += A[a, j] * f[j]
                    bt += A[b, j] * f[j]
            fn, ft = solve_contact(law, dists[i], r, bn, bt, A[a, a], A[a, b], A[b, a], A[b, b])
            change = max(change, abs(fn - f[a]), abs(ft - f[b]))
            scale = max(scale, abs(fn))
            f[a] = fn
            f[b] = ft
        bd = v0[d]
        for j in range(d):
            bd += A[d, j] * f[j]
        fd = -damper_c * bd / (1.0 + damper_c * A[d, d])
        change = max(change, abs(fd - f[d]))
        f[d] = fd
        if m == 0 or change <= tol * scale:
            return True
    return False
