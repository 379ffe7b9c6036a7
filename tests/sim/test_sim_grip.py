"""The compiled slip loop against a plain Python loop over the terrain's contacts:
identical slip columns on simulated trajectories, obstacle-corner contacts included."""

import numpy as np
import pytest

from surrogate.sim import SimConfig, simulate
from surrogate.sim.grip import grip_columns, slip_ratio, slip_samples
from surrogate.sim.kinematics import wheel_centres
from surrogate.sim.terrain import FRONT_CORNER, GROUND, contacts

CFG = SimConfig()
WR = CFG.vehicle.wheel_radius_m


def _python_slip_samples(traj, wheel, start=0, stop=None):
    """One contact at a time through :func:`contacts`, in Python."""
    g, r = traj.geometry, WR
    n = traj.data.shape[0]
    ks = np.arange(n)[slice(start, stop)]
    nxt = np.minimum(ks + 1, n - 1)

    def centres(rows):
        th = traj["theta"][rows]
        return wheel_centres(
            traj["x"][rows], traj["z"][rows], traj["vx"][rows], traj["vz"][rows],
            traj["theta_dot"][rows], np.cos(th), np.sin(th), traj["qfx"][rows],
            traj["qfz"][rows], traj["vfx"][rows], traj["vfz"][rows], traj["qrz"][rows],
            traj["vrz"][rows], g.front_attach_x_m, g.front_attach_z_m, g.rear_attach_x_m,
            g.rear_attach_z_m)

    pos, vel = centres(ks), centres(nxt)
    j = 0 if wheel == "front" else 4
    omega = traj["theta_dot"][nxt] + traj["wf" if wheel == "front" else "wr"][nxt]
    n_ground, n_obs = traj[f"n_{wheel}_ground"][ks], traj[f"n_{wheel}_obs"][ks]
    idx, roll, tang, feats = [], [], [], []
    for k in np.flatnonzero((n_ground > 0.0) | (n_obs > 0.0)):
        for feat, dist, nx, nz in contacts(pos[j][k], pos[j + 1][k], r, traj.x0_m, traj.x1_m,
                                           traj.trial.ho_m):
            if (n_ground[k] if feat == GROUND else n_obs[k]) > 0.0:
                idx.append(k)
                feats.append(feat)
                roll.append(omega[k] * dist)
                tang.append(vel[j + 2][k] * nz - vel[j + 3][k] * nx)
    roll, tang = np.asarray(roll, float), np.asarray(tang, float)
    return (np.asarray(idx, int) + (start or 0), slip_ratio(roll, tang), tang - roll,
            np.asarray(feats, int))


@pytest.fixture(scope="module", params=[(0.5, 9.0, 1.6), (0.9, 6.0, 0.4), (1.0, 3.0, 3.2),
                                        (0.25, 15.0, 6.4)],
                ids=["50wr-9", "90wr-6", "100wr-3", "25wr-15"])
def trajectory(request):
    h, v, c = request.param
    return simulate(h * WR, v, c, config=CFG)


@pytest.mark.parametrize("wheel", ["front", "rear"])
def test_compiled_slip_is_the_python_loop_bit_for_bit(trajectory, wheel):
    traj = trajectory.trajectory
    n = traj.data.shape[0]
    for start, stop in ((0, None), (n // 3, 2 * n // 3)):
        got = slip_samples(traj, wheel, start, stop)
        ref = _python_slip_samples(traj, wheel, start, stop)
        for a, b in zip(got, ref[:3], strict=True):
            assert a.shape == b.shape
            assert np.array_equal(a, b)
    if wheel == "front":
        assert np.any(_python_slip_samples(traj, wheel)[3] == FRONT_CORNER)


def test_grip_columns_are_the_dataset_row(trajectory):
    row = trajectory.row
    t = trajectory.trajectory["t"]
    i1 = int(np.searchsorted(t, row["t1_s"]))
    stop = len(t) if not np.isfinite(row["t2_s"]) else int(np.searchsorted(t, row["t2_s"])) + 1
    cols = grip_columns(trajectory.trajectory, i1, stop)
    for key, value in cols.items():
        assert row[key] == value
