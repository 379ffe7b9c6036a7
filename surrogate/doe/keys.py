"""The key of a trial: a hash of everything its result depends on.

A trial's row is a pure function of its factors, the full simulator config,
the simulator version and the function that runs it. The key hashes all four,
so a store never hands back a row computed under another config or version:
changing any of them makes every key new and the campaign runs again.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Iterable, Mapping

from surrogate.sim.config import SimConfig

__all__ = ["trial_key", "trial_keys", "canonical_trial"]


def _canonical_float(x) -> float | None:
    if x is None:
        return None
    x = float(x)
    if math.isnan(x):
        return None
    return 0.0 if x == 0.0 else x  # -0.0 and 0.0 are one trial


def canonical_trial(trial: Mapping) -> dict:
    """The factors of ``trial`` as plain floats (``tau_nm`` None for hold-speed).

    A trial run by a controller (closed-loop verification) also keeps its
    ``controller`` mapping of plain values, which then enters its key.

    Examples
    --------
    >>> canonical_trial({"ho_m": 0.02, "vc_m_s": 3, "cav_ns_mm": 0.4, "tau_nm": float("nan")})
    {'ho_m': 0.02, 'vc_m_s': 3.0, 'cav_ns_mm': 0.4, 'tau_nm': None}
    """
    out = {
        "ho_m": float(trial["ho_m"]),
        "vc_m_s": float(trial["vc_m_s"]),
        "cav_ns_mm": float(trial["cav_ns_mm"]),
        "tau_nm": _canonical_float(trial.get("tau_nm")),
    }
    if trial.get("controller") is not None:
        out["controller"] = {str(k): v for k, v in sorted(dict(trial["controller"]).items())}
    return out


def trial_key(trial: Mapping, config: SimConfig, version: str, function: str) -> str:
    """SHA-256 (hex) of a trial's factors, simulator config, version and trial function.

    Parameters
    ----------
    trial : mapping
        The factors ``ho_m``, ``vc_m_s``, ``cav_ns_mm``, ``tau_nm``.
    config : SimConfig
        The full simulator config (its :meth:`~SimConfig.digest` enters the key).
    version : str
        The simulator's version (``surrogate.__version__``).
    function : str
        ``"module:name"`` of the function that runs the trial.

    Returns
    -------
    str
        64 hexadecimal digits. Floats enter with full precision, so two
        trials share a key only if their factors are equal.

    Examples
    --------
    >>> from surrogate.sim.config import SimConfig
    >>> t = {"ho_m": 0.02, "vc_m_s": 3.0, "cav_ns_mm": 0.4, "tau_nm": None}
    >>> fn = "surrogate.sim:simulate_row"
    >>> k = trial_key(t, SimConfig(), "0.1.0", fn)
    >>> len(k), k == trial_key(dict(t, vc_m_s=3), SimConfig(), "0.1.0", fn)
    (64, True)
    >>> k == trial_key(t, SimConfig(), "0.1.1", fn)
    False
    """
    return _key(trial, config.digest(), version, function)


def trial_keys(trials: Iterable[Mapping], config: SimConfig, version: str,
               function: str) -> list[str]:
    """:func:`trial_key` of each of ``trials`` (the config is hashed once)."""
    digest = config.digest()
    return [_key(t, digest, version, function) for t in trials]


def _key(trial: Mapping, config_digest: str, version: str, function: str) -> str:
    blob = json.dumps(
        {
            "trial": canonical_trial(trial),
            "config": config_digest,
            "version": str(version),
            "function": str(function),
        },
        sort_keys=True,
        separators=(",", ":"),
    )
    return hashlib.sha256(blob.encode()).hexdigest()
