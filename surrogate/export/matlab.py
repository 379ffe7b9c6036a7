"""MATLAB / Simulink export: a ``.mat`` of the table, lookup-table parameters, surface functions.

Files (``P`` the prefix):

- ``P_table.mat`` (MAT 5, :func:`scipy.io.savemat`): ``vc_bp_m_s`` and
  ``ho_bp_m`` (columns), the policy's single midpoints ``vc_mid_m_s`` and
  ``ho_mid_m`` (columns), ``cav_ns_mm``, ``tau_nm``, ``feasible`` and
  ``torque_policy`` (``len(vc) x len(ho)``, rows vc), the fallbacks
  ``cav_fallback_ns_mm``, ``tau_fallback_nm``, ``policy_fallback`` and a
  ``meta`` struct (units, layout, interpolation, provenance); with a flight
  law, ``flight_law`` (parameter and motor-line values), ``flight_law_units``
  and ``flight_law_rule``;
- ``P_table_lut.m``: a script that loads the ``.mat`` and builds, for c_AV
  and τ, the parameters of a Simulink *2-D Lookup Table* block
  (``P_cav_block``: ``Table``, ``BreakpointsForDimension1`` = vc,
  ``BreakpointsForDimension2`` = hO, linear interpolation, clipped) and, in
  MATLAB with Simulink, ``Simulink.LookupTable`` objects ``P_cav_lut`` and
  ``P_tau_lut``;
- ``P_lookup.m``: ``[cav, tau, policy] = P_lookup(S, vc_m_s, ho_m)``, the
  exported semantics (clamped bilinear, fallback for a non-finite input) with
  ``interp2``, and the torque policy as ``P_policy`` computes it, in single:
  the nearest breakpoint cell on each axis, the index being the number of
  the single midpoints ``vc_mid_m_s`` / ``ho_mid_m`` (``(bp(k) + bp(k+1))
  / 2``, computed in double) that are ``<=`` the input, so a point on a
  midpoint goes up; a non-finite input gives ``policy_fallback``;
- with fits, one function per fitted metric, ``y = P_<metric>(vc_m_s,
  cav_ns_mm, ho_m)`` (``tau_nm`` a fourth argument where the metric depends
  on it), with the paper's coefficient names: ``e_ij`` for ΔEc (eq. 2),
  ``p_ij`` for the pitch rate (eq. 3), ``d_ij`` for CDWO (eq. 4), ``w_ij``
  for the wheel travel; ``i`` the power of vc, ``j`` of c_AV (then ``k`` of
  τ). Coefficients are tabulated per fitted height and interpolated
  linearly in hO between them, as the fits themselves do.
"""

from __future__ import annotations

import io
import re

import numpy as np

from surrogate import __version__
from surrogate.crossing_table import check_table, fallbacks, policy_codes, policy_fallback
from surrogate.crossing_table import provenance as _provenance
from surrogate.errors import InputError
from surrogate.export._common import check_c_prefix, check_float32_breakpoints
from surrogate.export.flight_params import flight_mat
from surrogate.export.interp import policy_midpoints

__all__ = ["matlab_files", "mat_bytes", "surface_function", "COEFFICIENT_LETTERS", "files"]

#: Letter of the paper's coefficient names per metric.
COEFFICIENT_LETTERS = {"delta_ec_j": "e", "pitch_rate_t2_rad_s": "p",
                       "pitch_rate_t2_rad_s@tau": "p", "cdwo_s": "d", "dxw_max_m": "w"}
_ARG = {"vc_m_s": "vc_m_s", "cav_ns_mm": "cav_ns_mm", "tau_nm": "tau_nm"}
_HEADER = b"MATLAB 5.0 MAT-file, written by surrogate"


def mat_bytes(table) -> bytes:
    """The bytes of ``P_table.mat`` (deterministic: the header names no date)."""
    from scipy.io import savemat

    cav_fb, tau_fb = fallbacks(table)
    meta = {
        "units": {"vc_bp_m_s": "m/s", "ho_bp_m": "m", "cav_ns_mm": "N s/mm", "tau_nm": "N m"},
        "layout": "rows vc (Breakpoints1), columns hO (Breakpoints2)",
        "interpolation": "bilinear; inputs clamped to the breakpoint range; a non-finite input "
                         "returns the fallback",
        "torque_policy": "1 constant tau, 0 hold-speed; nearest breakpoint on each axis: cell "
                         "k+1 when single(input) >= vc_mid_m_s(k) / ho_mid_m(k), the single "
                         "midpoints (bp(k) + bp(k+1)) / 2 (a tie goes up); a non-finite input "
                         "returns policy_fallback",
        **_provenance(table),
    }
    data = {
        "vc_bp_m_s": np.asarray(table.vc_m_s, float)[:, None],
        "ho_bp_m": np.asarray(table.ho_m, float)[:, None],
        "vc_mid_m_s": policy_midpoints(table.vc_m_s).astype(np.float32)[:, None],
        "ho_mid_m": policy_midpoints(table.ho_m).astype(np.float32)[:, None],
        "cav_ns_mm": table.grid("cav_ns_mm").astype(float),
        "tau_nm": table.grid("tau_nm").astype(float),
        "feasible": table.grid("feasible").astype(np.uint8),
        "torque_policy": policy_codes(table).astype(np.uint8),
        "cav_fallback_ns_mm": float(cav_fb),
        "tau_fallback_nm": float(tau_fb),
        "policy_fallback": float(policy_fallback(table)),
        "meta": meta,
        **flight_mat(table),
    }
    buf = io.BytesIO()
    savemat(buf, data, format="5", do_compression=False, oned_as="column")
    raw = bytearray(buf.getvalue())
    raw[:116] = _HEADER.ljust(116, b" ")  # the default header holds the creation time
    return bytes(raw)


def _lut_script(P: str) -> str:
    blocks = []
    for col, unit, what in (("cav_ns_mm", "N s/mm", "cav"), ("tau_nm", "N m", "tau")):
        blocks.append(f"""
% Parameters of a Simulink 2-D Lookup Table block for {what} ({unit})
{P}_{what}_block = struct( ...
    'Table', S.{col}, ...
    'BreakpointsForDimension1', S.vc_bp_m_s, ...
    'BreakpointsForDimension2', S.ho_bp_m, ...
    'InterpMethod', 'Linear point-slope', ...
    'ExtrapMethod', 'Clip');
if exist('Simulink.LookupTable') == 8  % MATLAB with Simulink
    {P}_{what}_lut = Simulink.LookupTable;
    {P}_{what}_lut.Table.Value = S.{col};
    {P}_{what}_lut.Table.Unit = '{unit}';
    {P}_{what}_lut.Breakpoints(1).Value = S.vc_bp_m_s;
    {P}_{what}_lut.Breakpoints(1).Unit = 'm/s';
    {P}_{what}_lut.Breakpoints(2).Value = S.ho_bp_m;
    {P}_{what}_lut.Breakpoints(2).Unit = 'm';
    {P}_{what}_lut.BreakpointsSpecification = 'Explicit values';
end""")
    return f"""% {P}_table_lut.m: Simulink lookup-table parameters of {P}_table.mat.
% Generated by surrogate {__version__}. Rows: vc (m/s, Breakpoints1);
% columns: hO (m, Breakpoints2). The block clips its inputs like the exported
% C; a NaN input needs the fallback guard of {P}_lookup.m in front of it.
S = load('{P}_table.mat');
{''.join(blocks)}
"""


def _lookup_function(P: str) -> str:
    return f"""function [cav, tau, policy] = {P}_lookup(S, vc_m_s, ho_m)
% {P.upper()}_LOOKUP  c_AV (N s/mm), tau (N m) and the torque policy at vc_m_s (m/s), ho_m (m).
%   S = load('{P}_table.mat'). c_AV and tau: bilinear interpolation; each
%   input clamped to its breakpoint range; a non-finite input returns the
%   fallback. The semantics of {P}_table.c (which computes in single
%   precision). policy (1 constant tau, 0 hold-speed): the code of the
%   nearest breakpoint cell on each axis, computed in single like
%   {P}_policy: the index is the number of the single midpoints
%   S.vc_mid_m_s / S.ho_mid_m that are <= single(input), so a point on a
%   midpoint goes up; a non-finite input returns S.policy_fallback.
bad = ~isfinite(vc_m_s) | ~isfinite(ho_m);
vc = min(max(vc_m_s, S.vc_bp_m_s(1)), S.vc_bp_m_s(end));
ho = min(max(ho_m, S.ho_bp_m(1)), S.ho_bp_m(end));
vc(bad) = S.vc_bp_m_s(1);
ho(bad) = S.ho_bp_m(1);
cav = interp2(S.ho_bp_m, S.vc_bp_m_s, S.cav_ns_mm, ho, vc, 'linear');
tau = interp2(S.ho_bp_m, S.vc_bp_m_s, S.tau_nm, ho, vc, 'linear');
cav(bad) = S.cav_fallback_ns_mm;
tau(bad) = S.tau_fallback_nm;
vs = single(vc_m_s);
hs = single(ho_m);
i = sum(bsxfun(@le, single(S.vc_mid_m_s(:)).', vs(:)), 2) + 1;
j = sum(bsxfun(@le, single(S.ho_mid_m(:)).', hs(:)), 2) + 1;
policy = reshape(double(S.torque_policy(sub2ind(size(S.torque_policy), i, j))), size(vs));
policy(~isfinite(vs) | ~isfinite(hs)) = S.policy_fallback;
end
"""


def _mnum(x) -> str:
    return f"{float(x):.17g}"


def _fn_name(P: str, metric: str) -> str:
    name = f"{P}_" + re.sub(r"[^A-Za-z0-9_]", "_", metric)
    if len(name) > 63:
        raise InputError(f"MATLAB function name {name!r} is longer than 63 characters; use a "
                         "shorter --prefix")
    return name


def surface_function(fits, metric: str, prefix: str = "crossing") -> tuple[str, str]:
    """(file name, text) of the MATLAB function of one fitted metric."""
    variables = tuple(fits.variables(metric))
    levels = np.asarray(fits.ho_levels_m, float)
    per_level = [fits.polynomial(metric, float(h)) for h in levels]
    terms = sorted({tuple(int(e) for e in row) for exps, _ in per_level for row in exps},
                   key=lambda t: (sum(t), tuple(-x for x in t)))
    col = {t: k for k, t in enumerate(terms)}
    coef = np.zeros((levels.size, len(terms)))
    for n, (exps, c) in enumerate(per_level):
        for row, v in zip(exps, c, strict=True):
            coef[n, col[tuple(int(e) for e in row)]] += float(v)
    letter = COEFFICIENT_LETTERS.get(metric, "c")
    names = [letter + "".join(str(e) for e in t) for t in terms]
    if len(set(names)) != len(names):  # a power above 9: separate the digits
        names = [letter + "_".join(str(e) for e in t) for t in terms]
    name = _fn_name(prefix, metric)
    args = [_ARG[v] for v in variables]
    sig = ", ".join([a for a in args if a != "tau_nm"] + ["ho_m"]
                    + (["tau_nm"] if "tau_nm" in args else []))
    poly = []
    for nm, t in zip(names, terms, strict=True):
        factors = [nm] + [f"{a}.^{e}" if e > 1 else a for a, e in zip(args, t, strict=True)
                          if e > 0]
        poly.append(" .* ".join(factors))
    rows = ";\n    ".join(" ".join(_mnum(v) for v in row) for row in coef)
    lv = " ".join(_mnum(h) for h in levels)
    assign = "\n".join(f"{nm} = c(:, {k + 1});" for k, nm in enumerate(names))
    text = f"""function y = {name}({sig})
% {name.upper()}  fitted surface of {metric} (surrogate {__version__}).
%   y = {' + '.join(p.replace(' .* ', '*').replace('.^', '^') for p in poly)}
%   Coefficients per fitted height ho_levels_m, linear in ho_m between them;
%   ho_m outside the fitted heights is an error. Arguments broadcast.
ho_levels_m = [{lv}];
% one row per fitted height; columns {', '.join(names)}
coef = [{rows}];
if any(ho_m(:) < ho_levels_m(1) - 1e-12 | ho_m(:) > ho_levels_m(end) + 1e-12)
    error('{name}: ho_m must lie within the fitted heights [%g, %g] m', ...
          ho_levels_m(1), ho_levels_m(end));
end
h = min(max(ho_m(:), ho_levels_m(1)), ho_levels_m(end));
if numel(ho_levels_m) == 1
    c = repmat(coef, numel(h), 1);
else
    c = interp1(ho_levels_m(:), coef, h, 'linear');
end
{assign}
{'; '.join(f'{nm} = reshape({nm}, size(ho_m))' for nm in names)};
y = {' + '.join(poly)};
end
"""
    return f"{name}.m", text


def matlab_files(table, prefix: str = "crossing", fits=None) -> dict[str, str | bytes]:
    """File name -> content of the MATLAB export (the surface functions only with ``fits``)."""
    check_c_prefix(prefix, "MATLAB name")
    check_table(table)
    check_float32_breakpoints(table)  # the policy lookup runs in single, like the float C
    files: dict[str, str | bytes] = {
        f"{prefix}_table.mat": mat_bytes(table),
        f"{prefix}_table_lut.m": _lut_script(prefix),
        f"{prefix}_lookup.m": _lookup_function(prefix),
    }
    if fits is not None:
        for metric in fits.metrics:
            name, text = surface_function(fits, metric, prefix)
            files[name] = text
    return files


def files(table, prefix: str = "crossing", *, addresses=None, fits=None) -> dict[str, str | bytes]:
    """File name -> content of the ``mat`` format."""
    return matlab_files(table, prefix, fits)
