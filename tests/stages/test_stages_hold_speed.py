"""Through the API, fits without a torque factor give a table that holds the speed in
every cell, as the pipeline's table of such a DoE, and says so; no τ is set by rule."""

import numpy as np

import surrogate
from surrogate.crossing_table import policy_codes, read_table
from surrogate.optimise.config import GridConfig
from surrogate.surfaces.synthetic import synthetic_dataset


def test_fit_dataset_then_optimise_fits_holds_the_speed_and_says_so(tmp_path):
    data = tmp_path / "dataset.csv"
    synthetic_dataset(seed=0, n_failed=0).to_csv(data, index=False)
    fits = surrogate.fit_dataset(data, surrogate.FitOptions(select=False))
    config = surrogate.OptimiseConfig(grid=GridConfig(vc_m_s=(4.0, 8.0, 12.0),
                                                      ho_pct_wr=(25.0, 50.0)))
    table = surrogate.optimise_fits(fits, config, out=tmp_path / "table.csv")
    f = table.frame
    assert (f["torque_policy"] == "hold-speed").all()
    assert set(f["tau_source"]) == {"hold-speed"}
    assert table.meta["tau_source"] == "hold-speed" and not table.meta["tau_rule"]
    assert "no torque factor" in table.meta["hold_speed"]
    # the torque of no crossing, not the middle of the quasi-static bounds
    assert np.all(f["tau_nm"] == config.fallback.nonfinite_tau_nm)
    assert not np.allclose(f["tau_nm"], 0.5 * (f["tau_min_nm"] + f["tau_max_nm"]))
    # what is written reads back as a table that applies no τ anywhere
    again = read_table(tmp_path / "table.csv")
    assert (policy_codes(again) == 0).all()
    assert again.meta["hold_speed"] == table.meta["hold_speed"]
