"""A stand-in trial function whose metrics depend on known vehicle parameters.

ΔEc grows with the total mass only, the maximum wheel torque is the motor
limit, the wheel travel is the cylinder stroke's limit: a sensitivity study
run on it must find exactly those dependencies.
"""

from __future__ import annotations

import math
import time

from surrogate.sim.columns import DATASET_COLUMNS


def fake_row(trial, config):
    ho, vc, cav = float(trial["ho_m"]), float(trial["vc_m_s"]), float(trial["cav_ns_mm"])
    v = config.vehicle
    time.sleep(0.005)
    row = dict.fromkeys(DATASET_COLUMNS, math.nan)
    row.update(
        ho_m=ho, vc_m_s=vc, cav_ns_mm=cav, tau_nm=math.nan, torque_policy="hold-speed",
        status="ok", message="", crossed=True, tipped_over=False,
        t1_s=0.03, t_collision_end_s=0.03 + ho / vc, t2_s=0.03 + 0.3 / vc, t3_s=0.06,
        delta_ec_j=v.total_mass_kg * vc * ho * (1 + 0.1 * cav),
        pitch_rate_t2_rad_s=vc * ho / 0.0745, cdwo_s=ho / vc / (1 + cav),
        front_contact_s=2 * ho / vc, dxw_max_m=v.dxw_limit_m * ho / 0.08,
        dxw_limit_m=v.dxw_limit_m, dxw_exceeds_limit=False,
        speed_loss_m_s=0.1 * ho * vc * cav, apogee_m=0.13 + ho,
        tau_max_nm=config.drive.motor_torque_limit_nm, tau_mean_nm=0.1, n_steps=100,
    )
    for extra in ("landing_s", "airborne_s", "landing_pitch_deg", "max_abs_pitch_deg"):
        if extra in row:
            row[extra] = 1.0
    if "lands_on_wheels" in row:
        row["lands_on_wheels"] = True
    return row
