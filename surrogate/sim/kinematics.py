"""State of the planar vehicle and the kinematics of its wheel centres and chassis."""

from __future__ import annotations

import math

from surrogate.sim._jit import compiled

__all__ = ["read_state", "wheel_centres", "chassis_strikes"]


def read_state(s):
    """Reduced state of one side from ``getJointStates`` of ``READ_JOINTS``.

    Returns ``(X, Z, th, vX, vZ, thd, qfx, qfz, vfx, vfz, wf, qrz, vrz, wr)``.
    """
    return (s[0][0], s[1][0], s[2][0], s[0][1], s[1][1], s[2][1],
            s[3][0], s[4][0], s[3][1], s[4][1], s[5][1], s[6][0], s[6][1], s[7][1])


def wheel_centres(X, Z, vX, vZ, thd, ct, st, qfx, qfz, vfx, vfz, qrz, vrz, ax_f, az_f, ax_r, az_r):
    """World positions and velocities of the front and rear wheel centres.

    ``ct, st`` are cos and sin of the pitch joint angle (positive nose-down);
    ``ax_*, az_*`` the attachment points in the chassis frame. Returns
    ``(cfx, cfz, vcfx, vcfz, crx, crz, vcrx, vcrz)``.
    """
    fxl, fzl = ax_f + qfx, az_f + qfz
    dfx, dfz = ct * fxl + st * fzl, -st * fxl + ct * fzl
    rzl = az_r + qrz
    drx, drz = ct * ax_r + st * rzl, -st * ax_r + ct * rzl
    return (X + dfx, Z + dfz,
            vX + thd * dfz + ct * vfx + st * vfz, vZ - thd * dfx - st * vfx + ct * vfz,
            X + drx, Z + drz,
            vX + thd * drz + st * vrz, vZ - thd * drx + ct * vrz)


@compiled
def chassis_strikes(X, Z, ct, st, half_length, half_height, x0, x1, h) -> bool:
    """Whether a corner of the chassis box (centred on the CoG) is below the terrain.

    The chassis has no contact force in the model; a corner below the ground
    or the obstacle's top face marks a body strike, where the model ends.
    """
    for lx, lz in ((half_length, -half_height), (-half_length, -half_height),
                   (half_length, half_height), (-half_length, half_height)):
        px = X + ct * lx + st * lz
        pz = Z - st * lx + ct * lz
        top = h if x0 <= px <= x1 else 0.0
        if pz < top:
            return True
    return False


def pitch_deg(theta_joint_rad: float) -> float:
    """Reported pitch (nose-up positive, degrees) from the pitch joint angle."""
    return -math.degrees(theta_joint_rad)


#: :func:`wheel_centres` compiled, for the step kernel (:mod:`surrogate.sim.stepforces`).
wheel_centres_compiled = compiled(wheel_centres)
