"""Figure 7a stays readable past the impact spikes of a fast crossing."""

import numpy as np

from surrogate.sim import simulate
from surrogate.sim.plots import plot_trials, spike_limits


def test_a_fast_crossing_keeps_its_acceleration_readable(tmp_path):
    res = simulate(0.25 * 0.0745, 12.0, 1.6)
    a = res.series()["accel_x_m_s2"].to_numpy(float)
    lim = spike_limits(a)
    assert lim is not None  # the collisions' spikes dwarf the rest of the curve
    lo, hi = lim
    inside = (a >= lo) & (a <= hi)
    assert inside.mean() > 0.98 and np.abs(a).max() > 3 * (hi - lo)
    out = plot_trials([res], tmp_path / "trial.png")
    assert out.stat().st_size > 10_000
