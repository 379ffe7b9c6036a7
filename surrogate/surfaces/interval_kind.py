"""Which prediction interval of the fits a rule uses: observation or conformal.

A fit set holds the observation interval of every surface (``prediction ± t
s``, MATLAB ``predint``); one that also holds a cross-conformal (CV+)
interval lists ``"conformal"`` in ``fits.interval_kinds``. The optimiser's
robust rules, the closed-loop coverage check and the held-out validation ask
for a kind by name: ``"auto"`` takes the conformal interval where the fits
hold it and the observation interval otherwise.
"""

from __future__ import annotations

from surrogate.checks import INTERVAL_CHOICES
from surrogate.errors import InputError

__all__ = ["INTERVAL_CHOICES", "interval_kinds", "resolve_interval_kind"]


def interval_kinds(fits) -> tuple:
    """The interval kinds ``fits`` support (``("observation",)`` when they do not say).

    Examples
    --------
    >>> interval_kinds(object())
    ('observation',)
    """
    kinds = getattr(fits, "interval_kinds", None)
    if kinds is None:
        return ("observation",)
    return tuple(kinds() if callable(kinds) else kinds)


def resolve_interval_kind(fits, requested: str = "auto",
                          option: str = "constraint.interval") -> str:
    """The interval kind a rule uses with ``fits`` for the setting ``requested``.

    Parameters
    ----------
    fits : FitSet-like
        The fits; their ``interval_kinds`` (when present) list the kinds they hold.
    requested : {"auto", "observation", "conformal"}
        ``"auto"``: ``"conformal"`` when the fits hold it, else ``"observation"``.
    option : str
        The name of the setting, for the error message.

    Returns
    -------
    str
        ``"observation"`` or ``"conformal"``.

    Raises
    ------
    InputError
        ``requested`` is not a choice, or names a kind the fits lack.

    Examples
    --------
    >>> resolve_interval_kind(object())
    'observation'
    >>> class Conformal:
    ...     interval_kinds = ("observation", "conformal")
    >>> resolve_interval_kind(Conformal())
    'conformal'
    """
    if requested not in INTERVAL_CHOICES:
        raise InputError(f"{option} must be one of {', '.join(INTERVAL_CHOICES)}, got "
                         f"{requested!r}")
    kinds = interval_kinds(fits)
    if requested == "auto":
        return "conformal" if "conformal" in kinds else "observation"
    if requested not in kinds:
        raise InputError(f"{option} = {requested!r} needs fits that hold the {requested} "
                         f"interval, and these hold only {', '.join(kinds)}; refit with "
                         f"conformal intervals or set {option} = 'auto'")
    return requested
