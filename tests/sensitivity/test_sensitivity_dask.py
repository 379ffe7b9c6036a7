"""A sensitivity study on a Dask LocalCluster gives the indices of the local pool."""

from __future__ import annotations

import pandas as pd
import pytest

from surrogate.sensitivity import load_sensitivity_study, run_sensitivity

distributed = pytest.importorskip("distributed")

STUDY = """\
[study]
name = "dask"
run_dir = "{run}"
trial_function = "sens_fake_sim:fake_row"
[design]
ho_wr = [0.25, 0.5]
vc_m_s = [9.0, 12.0]
cav_ns_mm = [0.4]
[parameters]
names = ["mass_kg", "cylinder_stroke_m"]
[morris]
trajectories = 2
[sobol]
parameters = 0
"""


def study(tmp_path, name):
    p = tmp_path / f"{name}.toml"
    p.write_text(STUDY.format(run=tmp_path / name))
    return load_sensitivity_study(p)


def test_the_cluster_gives_the_local_indices(tmp_path):
    local = run_sensitivity(study(tmp_path, "local"), jobs=2, progress=False, figures=False)
    with distributed.LocalCluster(n_workers=2, processes=True, host="127.0.0.1",
                                  threads_per_worker=1, dashboard_address="127.0.0.1:0") as c:
        dask = run_sensitivity(study(tmp_path, "dask"), scheduler=c.scheduler_address,
                               progress=False, figures=False)
    assert dask.summary["backend"].startswith("dask (tcp://127.0.0.1:")
    assert dask.summary["simulated"] == local.summary["simulated"] > 0
    pd.testing.assert_frame_equal(dask.morris, local.morris)
    assert dask.sobol.empty and not dask.sobol_parameters
