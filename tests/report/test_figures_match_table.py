"""The table's figures draw what the table holds: each heatmap cell prints its cell's value,
τ is blank where the drive holds the speed, each Pareto panel stars the table's choice and
names its feasibility and binding constraint as the table does."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.collections import QuadMesh

from surrogate.crossing_table import CrossingTable
from surrogate.optimise import OptimiseConfig, demo_fits, optimise_table
from surrogate.optimise.config import GridConfig
from surrogate.optimise.plots import pareto_cells, pareto_fronts, table_heatmaps

CFG = OptimiseConfig(grid=GridConfig(vc_m_s=(3.0, 6.0, 9.0, 12.0, 15.0),
                                     ho_pct_wr=(25.0, 50.0, 75.0, 100.0)))


@pytest.fixture(scope="module")
def table():
    return optimise_table(demo_fits(), CFG)


def _policy_table(table):
    frame = table.frame.copy()
    frame["torque_policy"] = np.where(np.arange(len(frame)) % 3 == 0, "hold-speed", "constant")
    return CrossingTable(frame, table.vc_m_s, table.ho_m, table.meta)


def _printed(ax):
    """The values printed in a heatmap's cells, keyed by (vc, hO in mm)."""
    return {(round(t.get_position()[1], 6), round(t.get_position()[0], 6)): t.get_text()
            for t in ax.texts}


def test_every_heatmap_cell_prints_the_tables_value(table):
    fig = table_heatmaps(table)
    cav_ax, tau_ax = fig.axes[0], fig.axes[2]  # each panel is followed by its colour bar
    cav, tau = _printed(cav_ax), _printed(tau_ax)
    f = table.frame
    hold = (f["torque_policy"] == "hold-speed") if "torque_policy" in f else np.zeros(len(f), bool)
    assert len(cav) == len(f) and len(tau) == int((~hold).sum())  # τ blank where speed is held
    for (_, row), held in zip(f.iterrows(), hold, strict=True):
        key = (round(row["vc_m_s"], 6), round(1e3 * row["ho_m"], 6))
        assert cav[key] == f"{row['cav_ns_mm']:.2g}"
        if not held:
            assert tau[key] == f"{row['tau_nm']:.2f}"


def test_tau_is_blank_in_hold_speed_cells_and_the_policy_is_mapped(table):
    pt = _policy_table(table)
    fig = table_heatmaps(pt)
    panels = [ax for ax in fig.axes if any(isinstance(c, QuadMesh) for c in ax.collections)
              and ax.get_xlabel()]
    assert [ax.get_title() for ax in panels] == [
        "c_AV chosen per cell", "τ per cell (blank: hold speed)", "torque policy per cell"]
    hold = pt.grid("torque_policy") == "hold-speed"
    mesh = next(c for c in panels[1].collections if isinstance(c, QuadMesh))
    mask = np.ma.getmaskarray(mesh.get_array()).reshape(hold.shape)
    assert (mask == hold).all()
    assert len(panels[1].texts) == int((~hold).sum())
    policy = next(c for c in panels[2].collections if isinstance(c, QuadMesh))
    assert (np.asarray(policy.get_array()).reshape(hold.shape) == (~hold)).all()



def test_each_pareto_panel_stars_the_tables_choice_with_its_status(table):
    frame = table.frame.copy()
    cells = pareto_cells(table)
    # make the middle cell a fallback: the panel must say so from the table
    vc, ho = cells[1]
    k = int(np.argmin(np.abs(frame["vc_m_s"] - vc) + np.abs(frame["ho_m"] - ho)))
    frame.loc[frame.index[k], ["feasible", "reason"]] = [
        False, "dxw: predicted wheel travel above the limit; fallback c_AV (max)"]
    edited = CrossingTable(frame, table.vc_m_s, table.ho_m, table.meta)
    fig = pareto_fronts(demo_fits(), CFG, cells, edited)
    panels = [ax for ax in fig.axes if ax.get_xlabel() == "ΔEc (J)"]
    assert len(panels) == 2 * len(cells)
    for r, (vc, ho) in enumerate(cells):
        row = frame.iloc[int(np.argmin(np.abs(frame["vc_m_s"] - vc)
                                       + np.abs(frame["ho_m"] - ho)))]
        left, right = panels[2 * r], panels[2 * r + 1]
        star_l = [c.get_offsets()[0] for c in left.collections if c.get_sizes()[0] == 160]
        star_r = [c.get_offsets()[0] for c in right.collections if c.get_sizes()[0] == 160]
        assert np.allclose(star_l, [[row["delta_ec_j"], abs(row["pitch_rate_t2_rad_s"])]])
        assert np.allclose(star_r, [[row["delta_ec_j"], 1e3 * row["cdwo_s"]]])
        title = left.get_title()
        assert f"vc = {row['vc_m_s']:g} m/s" in title
        if bool(row["feasible"]):
            assert "chosen" in title and "binding" in title
            assert "no feasible" not in title and "fallback" not in title
        else:
            assert "fallback (wheel travel limit)" in title


def test_a_panels_status_is_in_words():
    from surrogate.optimise.plots import choice_status

    chosen = {"feasible": True, "binding": "p_tip;grip", "torque_policy": "constant",
              "reason": ""}
    assert choice_status(chosen) == "chosen, constant τ; binding: P(tip-over), grip"
    fallback = {"feasible": False, "binding": "none", "torque_policy": "hold-speed",
                "reason": "no admissible setting: P(tip) fails; extrapolated: beyond"}
    assert choice_status(fallback) == ("fallback (no admissible setting, beyond the speeds "
                                       "of the trials)")
