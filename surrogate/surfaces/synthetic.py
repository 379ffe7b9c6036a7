"""Synthetic DoE datasets with known response surfaces.

:func:`synthetic_dataset` returns a frame with every column of
:data:`surrogate.sim.columns.DATASET_COLUMNS`, on the paper's full factorial
(five heights, speeds and dampings), whose metrics are known polynomials of
``(vc, c_AV)`` -- the paper's forms for the three metrics, ``poly22`` for
``dxw_max_m`` -- plus Gaussian noise. The coefficients vary smoothly
(quadratically) with ``hO``. With ``torque_levels_nm`` the design adds
constant-torque trials and the pitch rate gains terms in ``tau``. The grip
columns: the rear wheel's friction saturates with the known probability
:func:`true_grip_probability` of the commanded (constant policy) or mean
(hold-speed) torque, its slip ratio grows linearly with it, and the front
wheel's never saturates. It serves the tests, the benchmark and the
examples; nothing in it is physics.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from surrogate.paper import TABLE1_CAV_NS_MM, TABLE1_HO_WR, TABLE1_VC_M_S, WHEEL_RADIUS_M
from surrogate.sim.columns import DATASET_COLUMNS
from surrogate.surfaces.terms import design_matrix, poly_terms

__all__ = [
    "synthetic_dataset",
    "true_polynomial",
    "true_grip_probability",
    "true_grip_torque",
    "PAPER_HO_M",
    "PAPER_VC_M_S",
    "PAPER_CAV_NS_MM",
    "WHEEL_RADIUS_M",
]

#: Table 1's obstacle heights in metres (m).
PAPER_HO_M = tuple(round(f * WHEEL_RADIUS_M, 9) for f in TABLE1_HO_WR)
#: Table 1's speeds (m/s).
PAPER_VC_M_S = TABLE1_VC_M_S
#: Table 1's front longitudinal dampings (N s/mm).
PAPER_CAV_NS_MM = TABLE1_CAV_NS_MM
DXW_LIMIT_M = 8.0 / 3.0 * 0.015

# coefficients at relative height r = hO / wr: c0 + c1 r + c2 r^2 (term order of the model)
_TRUTH = {
    "delta_ec_j": ("poly21", [
        (0.5, 2.0, 1.0), (0.05, 0.20, 0.10), (0.10, 0.30, 0.05),
        (0.010, 0.030, 0.010), (0.005, 0.010, 0.004),
    ]),
    "pitch_rate_t2_rad_s": ("poly32", [
        (0.2, 1.0, 0.5), (0.10, 0.30, 0.10), (0.30, 0.50, 0.20),
        (0.004, 0.010, 0.004), (0.010, 0.020, 0.005), (-0.040, -0.060, -0.020),
        (-0.0002, -0.0004, -0.0001), (-0.0005, -0.0008, -0.0002), (0.0004, 0.0008, 0.0002),
    ]),
    "cdwo_s": ("poly23", [
        (0.010, 0.020, 0.010), (-0.0010, -0.0015, -0.0005), (-0.0030, -0.0040, -0.0010),
        (0.00005, 0.00008, 0.00002), (0.00010, 0.00015, 0.00005), (0.0006, 0.0008, 0.0002),
        (-0.000005, -0.000008, -0.000002), (-0.00001, -0.00002, -0.000005),
        (-0.00004, -0.00005, -0.00001),
    ]),
    "dxw_max_m": ("poly22", [
        (0.010, 0.015, 0.005), (0.0010, 0.0015, 0.0005), (-0.0020, -0.0030, -0.0010),
        (0.00001, 0.00002, 0.00001), (-0.00005, -0.00008, -0.00002), (0.0002, 0.0003, 0.0001),
    ]),
}
_NOISE_SCALE = {
    "delta_ec_j": 0.2,
    "pitch_rate_t2_rad_s": 0.05,
    "cdwo_s": 0.0005,
    "dxw_max_m": 0.0005,
}
# pitch rate terms in tau: a*tau + b*vc*tau + c*cav*tau
_TAU_COEF = (-0.8, 0.02, 0.05)


def true_polynomial(metric: str, ho_m: float):
    """``(terms, coef)`` of the noiseless synthetic surface at ``ho_m``."""
    model, rows = _TRUTH[metric]
    r = ho_m / WHEEL_RADIUS_M
    coef = np.array([c0 + c1 * r + c2 * r * r for c0, c1, c2 in rows])
    return poly_terms(model), coef


#: Rear grip saturation: P = 1 / (1 + exp(-(tau - tau_50) / width)),
#: tau_50 = a + b vc + c hO / wr (N m).
_GRIP_TAU50 = (0.9, -0.03, -0.2)
_GRIP_WIDTH_NM = 0.05


def true_grip_probability(tau_nm, vc_m_s, ho_m):
    """The synthetic probability that the rear wheel's friction saturates."""
    a, b, c = _GRIP_TAU50
    tau50 = a + b * np.asarray(vc_m_s, float) + c * np.asarray(ho_m, float) / WHEEL_RADIUS_M
    return 1.0 / (1.0 + np.exp(-(np.asarray(tau_nm, float) - tau50) / _GRIP_WIDTH_NM))


def true_grip_torque(p, vc_m_s, ho_m):
    """The torque (N m) at which :func:`true_grip_probability` equals ``p``."""
    a, b, c = _GRIP_TAU50
    tau50 = a + b * np.asarray(vc_m_s, float) + c * np.asarray(ho_m, float) / WHEEL_RADIUS_M
    return tau50 + _GRIP_WIDTH_NM * np.log(p / (1.0 - p))


def _grip_columns(df: pd.DataFrame, tau, rng, noise: float) -> None:
    """The slip and grip columns (in place)."""
    n = len(df)
    df["slip_front_max"] = df.ho_m / WHEEL_RADIUS_M * 0.5 + noise * rng.normal(0.0, 0.01, n)
    df["slip_rear_max"] = 0.05 + 0.3 * tau + noise * rng.normal(0.0, 0.01, n)
    df["grip_saturated_front"] = False
    df["grip_saturated_rear"] = rng.random(n) < true_grip_probability(tau, df.vc_m_s, df.ho_m)


def _hold_speed_torque(vc, cav, ho):
    return 0.05 + 0.01 * vc + 0.002 * cav + 0.5 * ho


def _result_columns(df: pd.DataFrame, tau_mean) -> None:
    """The status, event-time and other result columns of ``ok`` trials, derived from the
    metrics (in place)."""
    df["status"] = "ok"
    df["message"] = ""
    df["crossed"] = True
    df["tipped_over"] = False
    df["t1_s"] = 1.0 / df.vc_m_s
    df["t_collision_end_s"] = df.t1_s + df.cdwo_s
    df["t2_contact_s"] = df.t1_s + 0.32 / df.vc_m_s + df.cdwo_s
    df["t2_s"] = df.t2_contact_s + 2e-4
    df["t3_s"] = df.t2_s + 0.05
    df["front_contact_s"] = df.cdwo_s * 1.5
    df["dxw_limit_m"] = DXW_LIMIT_M
    df["dxw_exceeds_limit"] = df.dxw_max_m > DXW_LIMIT_M
    df["speed_loss_m_s"] = df.delta_ec_j / (4.2 * df.vc_m_s)
    df["apogee_m"] = df.ho_m + 0.01 * df.vc_m_s
    df["tau_max_nm"] = tau_mean * 1.5
    df["tau_mean_nm"] = tau_mean
    # no landing pitch is modelled (empty, so the fits leave it out)
    df["landing_s"] = df.t2_s + 0.02 * df.vc_m_s
    df["airborne_s"] = df.landing_s - df.t2_s
    df["landing_pitch_deg"] = np.nan
    df["max_abs_pitch_deg"] = np.nan
    df["lands_on_wheels"] = True
    # no flight is modelled either (empty: no ballistic pitch-rate surface)
    for col in ("pitch_rate_flight_rad_s", "pitch_rate_flight_mean_rad_s",
                "touchdown_accel_peak_m_s2", "flight_active_s", "pitch_rate_ballistic_rad_s"):
        df[col] = np.nan
    df["n_steps"] = 20000


def _mark_failed(df: pd.DataFrame, rng, n_failed: int) -> None:
    """Mark ``n_failed`` random trials ``diverged`` / ``did-not-cross`` (in place)."""
    n = len(df)
    bad = rng.choice(n, size=n_failed, replace=False)
    status = np.where(np.arange(n_failed) % 2 == 0, "diverged", "did-not-cross")
    df.loc[bad, "status"] = status
    df.loc[bad, "message"] = "synthetic failure"
    df.loc[bad, "crossed"] = False
    df.loc[bad, "lands_on_wheels"] = False
    for col in ("delta_ec_j", "pitch_rate_t2_rad_s", "cdwo_s", "dxw_max_m", "t2_s"):
        df.loc[bad, col] = np.nan


def synthetic_dataset(
    *,
    seed: int = 0,
    ho_levels_m=PAPER_HO_M,
    vc_levels_m_s=PAPER_VC_M_S,
    cav_levels_ns_mm=PAPER_CAV_NS_MM,
    noise: float = 1.0,
    torque_levels_nm=None,
    n_failed: int = 0,
) -> pd.DataFrame:
    """A synthetic DoE dataset with the columns of the simulator's datasets.

    Parameters
    ----------
    seed : int, default=0
        Seed of the noise and of the failed trials.
    ho_levels_m, vc_levels_m_s, cav_levels_ns_mm : sequence of float
        Factor levels (default: the paper's).
    noise : float, default=1.0
        Multiplier of the noise standard deviation (0: exact polynomials).
    torque_levels_nm : sequence of float, optional
        Constant wheel torques of additional ``torque_policy="constant"``
        trials (a torque factor); default none (hold-speed only).
    n_failed : int, default=0
        Number of trials marked ``diverged`` / ``did-not-cross``.

    Returns
    -------
    pandas.DataFrame

    Examples
    --------
    >>> df = synthetic_dataset()
    >>> df.shape
    (125, 40)
    >>> sorted(df.status.unique())
    ['ok']
    """
    rng = np.random.default_rng(seed)
    policies = [("hold-speed", np.nan)]
    if torque_levels_nm is not None:
        policies += [("constant", float(t)) for t in torque_levels_nm]
    rows = []
    for ho in ho_levels_m:
        for policy, tau in policies:
            for vc in vc_levels_m_s:
                for cav in cav_levels_ns_mm:
                    rows.append((float(ho), float(vc), float(cav), tau, policy))
    df = pd.DataFrame(rows, columns=["ho_m", "vc_m_s", "cav_ns_mm", "tau_nm", "torque_policy"])
    n = len(df)
    X = df[["vc_m_s", "cav_ns_mm"]].to_numpy()
    hold = df.torque_policy.to_numpy() == "hold-speed"
    tau_mean = np.where(
        hold,
        _hold_speed_torque(df.vc_m_s, df.cav_ns_mm, df.ho_m),
        df.tau_nm.fillna(0.0),
    ) + noise * rng.normal(0.0, 0.002, n)
    for metric in _TRUTH:
        values = np.empty(n)
        for ho in np.unique(df.ho_m):
            sel = df.ho_m.to_numpy() == ho
            terms, coef = true_polynomial(metric, ho)
            values[sel] = design_matrix(X[sel], terms.array) @ coef
        if metric == "pitch_rate_t2_rad_s":
            a, b, c = _TAU_COEF
            values = values + tau_mean * (a + b * X[:, 0] + c * X[:, 1])
        values = values + noise * rng.normal(0.0, _NOISE_SCALE[metric], n)
        df[metric] = values
    df["cdwo_s"] = np.abs(df["cdwo_s"])
    _result_columns(df, tau_mean)
    if n_failed:
        _mark_failed(df, rng, n_failed)
    _grip_columns(df, np.where(hold, tau_mean, df.tau_nm.fillna(0.0)), rng, noise)
    return df[list(DATASET_COLUMNS)]
