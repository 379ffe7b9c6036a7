"""Figures of the simulator page: the section 3.1 trials and the rear collision.

Run: python docs/_scripts/sim_figures.py  (writes docs/_static/trial.png and
docs/_static/rear_collision.png; prints the section 3.1 table).
"""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from surrogate.sim import simulate  # noqa: E402
from surrogate.sim.plots import plot_trials  # noqa: E402

WR = 0.0745
STATIC = Path(__file__).resolve().parents[1] / "_static"


def main() -> None:
    results = [simulate(0.25 * WR, 12.0, c) for c in (0.4, 1.6, 6.4)]
    plot_trials(results, STATIC / "trial.png")
    print("c_AV  dEc(J)  pitch(rad/s)  CDWO(ms)  dxw(mm)  t2-t2c(ms)  landing pitch(deg)")
    for r in reversed(results):
        w = r.row
        print(f"{w['cav_ns_mm']:4g} {w['delta_ec_j']:7.2f} {w['pitch_rate_t2_rad_s']:8.2f} "
              f"{1e3 * w['cdwo_s']:9.2f} {1e3 * w['dxw_max_m']:8.2f} "
              f"{1e3 * (w['t2_s'] - w['t2_contact_s']):8.2f} {w['landing_pitch_deg']:10.1f}")
    res = results[1]
    tr, row = res.trajectory, res.row
    t = tr["t"]
    lo, hi = row["t2_contact_s"] - 0.5e-3, row["t2_s"] + 1.5e-3
    m = (t >= lo) & (t <= hi)
    ms = 1e3 * (t[m] - row["t2_contact_s"])
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True, constrained_layout=True)
    ax1.plot(ms, tr["n_rear_edge"][m], label="rear wheel on the obstacle's edge")
    ax1.plot(ms, tr["n_rear_ground"][m], label="rear wheel on the ground")
    ax1.set_yscale("symlog", linthresh=10.0)
    ax1.set_ylabel("normal force, one wheel (N)")
    ax1.legend(loc="upper right", fontsize=8)
    ax2.plot(ms, -tr["theta_dot"][m], color="C2")
    ax2.set_ylabel("chassis pitch rate (rad/s)")
    ax2.set_xlabel("time from the rear wheel's first contact, t2_contact (ms)")
    for ax in (ax1, ax2):
        ax.axvline(0.0, color="k", lw=0.8, ls=":")
        ax.axvline(1e3 * (row["t2_s"] - row["t2_contact_s"]), color="k", lw=0.8, ls="--")
    ax1.set_title("hO = 25 % wr, vc = 12 m/s, c_AV = 1.6 Ns/mm: t2_contact (dotted) and "
                  "t2 (dashed)", fontsize=9, loc="left")
    fig.savefig(STATIC / "rear_collision.png", dpi=110)
    print("wrote", STATIC / "trial.png", STATIC / "rear_collision.png")


if __name__ == "__main__":
    main()
