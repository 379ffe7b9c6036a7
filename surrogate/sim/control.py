"""The drive controller: a PI loop on wheel speed, or a constant torque in [t1, t2]."""

from __future__ import annotations

__all__ = ["SpeedController"]


class SpeedController:
    """Same torque on the four wheels; PI on the mean wheel-rim speed with anti-windup.

    Parameters
    ----------
    drive : DriveConfig
        Gains and the motor limit.
    vc_m_s : float
        Speed set-point.
    """

    __slots__ = ("vc", "kp", "ki", "limit", "integ")

    def __init__(self, drive, vc_m_s: float):
        self.vc = vc_m_s
        self.kp, self.ki = drive.speed_kp_nm_s_m, drive.speed_ki_nm_m
        self.limit = drive.motor_torque_limit_nm
        self.integ = 0.0

    def torque(self, rim_speed_m_s: float, dt: float) -> float:
        """PI torque (N m) for the measured mean rim speed; integrates over ``dt``."""
        lim = self.limit
        err = self.vc - rim_speed_m_s
        tau = self.kp * err + self.ki * self.integ
        # conditional integration: stop winding up while saturated in the error's direction
        if -lim < tau < lim or (tau >= lim > 0 and err < 0) or (tau <= -lim and err > 0):
            self.integ += err * dt
        return lim if tau > lim else (-lim if tau < -lim else tau)
