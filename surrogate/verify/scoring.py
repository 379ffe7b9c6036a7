"""The scalarised objective a table minimised, applied to simulated metrics.

The three minimised objectives are ΔEc, ``|pitch rate|`` and ``-CDWO``; the
pitch rate is the one the table minimised (its ``meta["pitch_model"]``): the
ballistic phase's own (``pitch_rate_ballistic_rad_s``) or the reading at t2.
Weights and method come from the table's meta (``config.method``):
``asf`` scores ``max_i w_i (f_hat_i - ref_i)``, every other method the
weighted sum ``sum_i w_i f_hat_i`` (the methods that pick a Pareto point by
another rule are compared by their weights). ``f_hat = (f - lo) / (hi - lo)``
uses the table's normalisation: the per-cell ranges of
``meta["normalisation"]`` (``{"lo": [[3 floats] per cell], "hi": ...}`` in the
table's row order) at the nearest cell when the meta holds them, else the
ranges of the table's own predicted objectives over its feasible cells.
"""

from __future__ import annotations

import numpy as np

__all__ = ["Scorer", "objectives"]


def objectives(delta_ec_j, pitch_rate_t2_rad_s, cdwo_s) -> np.ndarray:
    """The minimised objectives as an array (..., 3)."""
    return np.stack([np.asarray(delta_ec_j, float), np.abs(np.asarray(pitch_rate_t2_rad_s,
                     float)), -np.asarray(cdwo_s, float)], axis=-1)


class Scorer:
    """Score points with a table's scalarisation and normalisation."""

    def __init__(self, table):
        model = str(table.meta.get("pitch_model") or "")
        self.pitch = ("pitch_rate_ballistic_rad_s" if model.startswith("pitch_rate_ballistic")
                      else "pitch_rate_t2_rad_s")
        method = table.meta.get("config", {}).get("method", {})
        self.method = str(method.get("name", "weighted_sum"))
        self.weights = np.asarray(method.get("weights", (1.0, 1.0, 1.0)), float)
        self.reference = np.asarray(method.get("reference", (0.0, 0.0, 0.0)), float)
        self.vc_bp, self.ho_bp = np.asarray(table.vc_m_s, float), np.asarray(table.ho_m, float)
        norm = table.meta.get("normalisation")
        if isinstance(norm, dict) and "lo" in norm and "hi" in norm:
            lo = np.asarray(norm["lo"], float).reshape(self.vc_bp.size, self.ho_bp.size, 3)
            hi = np.asarray(norm["hi"], float).reshape(self.vc_bp.size, self.ho_bp.size, 3)
            self.source = "per-cell ranges from the table's meta"
        else:
            f = table.frame
            feas = f["feasible"].to_numpy(bool) if "feasible" in f else np.ones(len(f), bool)
            pitch = self.pitch if self.pitch in f else "pitch_rate_t2_rad_s"
            F = objectives(f["delta_ec_j"], f[pitch], f["cdwo_s"])
            F = F[feas] if feas.any() else F
            lo = np.broadcast_to(F.min(axis=0), (self.vc_bp.size, self.ho_bp.size, 3))
            hi = np.broadcast_to(F.max(axis=0), (self.vc_bp.size, self.ho_bp.size, 3))
            self.source = "ranges of the table's predicted objectives over its feasible cells"
        r = hi - lo
        tiny = 1e-12 * np.maximum(1.0, np.maximum(np.abs(lo), np.abs(hi)))
        self.lo, self.scale = lo, np.where(r > tiny, r, 1.0)

    def score(self, vc_m_s, ho_m, F) -> np.ndarray:
        """Scalarised objective at points ``(vc, ho)`` of objectives ``F`` (n, 3)."""
        vc, ho = np.atleast_1d(np.asarray(vc_m_s, float)), np.atleast_1d(np.asarray(ho_m, float))
        i = np.abs(vc[:, None] - self.vc_bp[None, :]).argmin(axis=1)
        j = np.abs(ho[:, None] - self.ho_bp[None, :]).argmin(axis=1)
        Fhat = (np.asarray(F, float) - self.lo[i, j]) / self.scale[i, j]
        if self.method == "asf":
            return np.max(self.weights * (Fhat - self.reference), axis=1)
        return Fhat @ self.weights
