"""Dataset column names of one trial (units in the names), in order."""

INPUT_COLUMNS = ("ho_m", "vc_m_s", "cav_ns_mm", "tau_nm", "torque_policy")
RESULT_COLUMNS = (
    "status", "message", "crossed", "tipped_over",
    "t1_s", "t_collision_end_s", "t2_contact_s", "t2_s", "t3_s",
    "delta_ec_j", "pitch_rate_t2_rad_s", "cdwo_s", "front_contact_s",
    "dxw_max_m", "dxw_limit_m", "dxw_exceeds_limit",
    "speed_loss_m_s", "apogee_m", "tau_max_nm", "tau_mean_nm",
    "landing_s", "airborne_s", "landing_pitch_deg", "max_abs_pitch_deg", "lands_on_wheels",
    "pitch_rate_flight_rad_s", "pitch_rate_flight_mean_rad_s", "touchdown_accel_peak_m_s2",
    "flight_active_s", "pitch_rate_ballistic_rad_s",
    "n_steps",
    "slip_front_max", "slip_rear_max", "grip_saturated_front", "grip_saturated_rear",
)
#: Result columns a dataset written before they existed lacks; reading one fills them with NaN.
OPTIONAL_COLUMNS = ("slip_front_max", "slip_rear_max", "grip_saturated_front",
                    "grip_saturated_rear", "pitch_rate_flight_rad_s",
                    "pitch_rate_flight_mean_rad_s", "touchdown_accel_peak_m_s2",
                    "flight_active_s", "pitch_rate_ballistic_rad_s")
DATASET_COLUMNS = INPUT_COLUMNS + RESULT_COLUMNS
STATUSES = ("ok", "did-not-cross", "diverged", "failed")
