import math

import pytest

from surrogate.sim.terrain import (
    BACK_CORNER,
    BACK_FACE,
    FRONT_CORNER,
    FRONT_FACE,
    GROUND,
    TOP,
    contacts,
)

R, X0, X1, H = 0.0745, 1.0, 2.0, 0.03


def feats(cx, cz, h=H):
    return {c[0]: c[1:] for c in contacts(cx, cz, R, X0, X1, h)}


def test_flat_ground_only():
    f = feats(0.0, 0.07)
    assert set(f) == {GROUND} and f[GROUND] == (0.07, 0.0, 1.0)


def test_corner_contact_normal_is_radial():
    cx, cz = X0 - 0.05, 0.074
    f = feats(cx, cz)
    dist, nx, nz = f[FRONT_CORNER]
    assert dist == pytest.approx(math.hypot(cx - X0, cz - H))
    assert (nx, nz) == pytest.approx(((cx - X0) / dist, (cz - H) / dist))
    assert GROUND in f


def test_front_face_when_centre_below_top():
    f = feats(X0 - 0.07, 0.06, h=0.0745)
    assert f[FRONT_FACE] == pytest.approx((0.07, -1.0, 0.0))


def test_top_face_and_back_features():
    assert feats(1.5, H + 0.07)[TOP] == pytest.approx((0.07, 0.0, 1.0))
    assert BACK_CORNER in feats(X1 + 0.03, H + 0.06)
    assert BACK_FACE in feats(X1 + 0.06, 0.02, h=0.0745)


def test_no_contact_in_the_air():
    assert feats(0.5, 0.2) == {} and feats(1.5, 0.2) == {}


def test_step_policy_of_wheels_with_and_without_features_near_them():
    from surrogate.sim import SimConfig
    from surrogate.sim.stepsize import StepPolicy

    policy = StepPolicy(SimConfig().solver)
    far = contacts(0.0, 0.5, R, X0, X1, 0.02)  # high above everything: no feature
    assert far == []
    assert policy.ticks(R, ((far, 0.0, 0.0, 0.0), (far, 0.0, 0.0, 0.0))) == policy.flight
    rolling = contacts(0.0, R - 1e-5, R + 0.01, X0, X1, 0.02)
    wheels = ((rolling, 5.0, 0.0, 5.0), (far, 5.0, 0.0, 5.0))
    assert policy.ticks(R, wheels) == policy.base
    assert policy.ticks(R, wheels, open_ground=True) == policy.ground
    assert policy.ticks(R, wheels, collision=True) == policy.fine


def test_compiled_code_is_cached_under_a_hash_of_the_whole_simulator(tmp_path, monkeypatch):
    """numba's own cache would miss an edit of a function that a cached one calls; the
    cache directory's name changes with any byte of any simulator module."""
    import shutil

    from surrogate.sim import _jit

    src = tmp_path / "sim"
    shutil.copytree(_jit._SOURCE, src, ignore=shutil.ignore_patterns("__pycache__"))
    monkeypatch.setattr(_jit, "_SOURCE", src)
    tag = _jit._source_tag()
    forces = src / "forces.py"
    forces.write_text(forces.read_text().replace("MAX_CONTACTS = 4", "MAX_CONTACTS = 5"))
    assert _jit._source_tag() != tag
    assert _jit._CACHE_DIR is not None and "numba-" in _jit._CACHE_DIR
