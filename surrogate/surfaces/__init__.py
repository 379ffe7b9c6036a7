"""Response surfaces of the crossing metrics per obstacle height.

MATLAB-style polynomial term sets (:mod:`~surrogate.surfaces.terms`), a
scikit-learn estimator with MATLAB's fit statistics
(:class:`PolynomialSurface`), per-height fitting of a DoE dataset with
cross-validation and model selection (:class:`FitSet`, written to a portable
FITS.json), constrained fits (:mod:`~surrogate.surfaces.constrained`),
figures (:mod:`~surrogate.surfaces.plots`), held-out validation
(:mod:`~surrogate.surfaces.validation`), the decision models chosen by
cross-validation with their CV+ intervals (:class:`DecisionSet`) and the
closed-loop calibration of those intervals (:class:`Calibration`).
"""

from surrogate.surfaces.calibration import Calibration
from surrogate.surfaces.crossval import kfold_rmse, loo_rmse_bruteforce
from surrogate.surfaces.decision import DecisionSet
from surrogate.surfaces.estimator import PolynomialSurface
from surrogate.surfaces.fitset import FitSet
from surrogate.surfaces.record import SurfaceFit
from surrogate.surfaces.selection import compare_models
from surrogate.surfaces.stats import GoodnessOfFit
from surrogate.surfaces.terms import TermSet, paper_terms, poly_terms
from surrogate.surfaces.validation import validate_heldout

__all__ = [
    "Calibration",
    "DecisionSet",
    "FitSet",
    "GoodnessOfFit",
    "PolynomialSurface",
    "SurfaceFit",
    "TermSet",
    "compare_models",
    "kfold_rmse",
    "loo_rmse_bruteforce",
    "paper_terms",
    "poly_terms",
    "validate_heldout",
]
