"""One band convention for the heights between fitted heights (:func:`height_band`):
the refinement's band scores, the closed-loop check's bands and the calibration's."""

import numpy as np

from surrogate.checks import COVERAGE_MIN_POINTS, COVERAGE_RANGE, height_band
from surrogate.surfaces.calibration import Calibration

LEVELS = [0.02, 0.04, 0.06]


def test_interior_heights_go_to_the_band_below_and_the_ends_are_closed():
    assert height_band([0.02, 0.03, 0.04, 0.05, 0.06], LEVELS).tolist() == [0, 0, 0, 1, 1]
    assert height_band([0.01, 0.07, np.nan], LEVELS).tolist() == [-1, -1, -1]
    assert height_band([0.01, 0.04, 0.07], LEVELS, clip=True).tolist() == [0, 0, 1]
    assert height_band([0.01, 0.05], [0.02], clip=True).tolist() == [0, 0]
    assert height_band([0.02], [0.02]).tolist() == [-1]  # one height: no band


def test_the_calibration_puts_a_point_at_an_interior_height_in_the_band_below():
    # 20 points exactly at the interior height 0.04 with score 3, 20 at 0.05 with score 1
    h = np.r_[np.full(20, 0.04), np.full(20, 0.05)]
    r = np.r_[np.full(20, 3.0), np.full(20, 1.0)]
    cal = Calibration.fit({"m": r}, {"m": h}, LEVELS, levels=(0.9,))
    assert cal.n["m"]["bands"] == [20, 20]
    assert cal.factor("m", 0.9, [0.04, 0.041]).tolist() == [3.0, 1.0]


def test_the_coverage_range_has_one_home():
    from surrogate.report import _intervals
    from surrogate.surfaces import validation
    from surrogate.verify import coverage

    assert COVERAGE_RANGE == (0.90, 0.99) and COVERAGE_MIN_POINTS == 20
    assert validation._COVERAGE_RANGE is COVERAGE_RANGE
    assert _intervals._RANGE is COVERAGE_RANGE
    assert coverage.COVERAGE_RANGE is COVERAGE_RANGE
