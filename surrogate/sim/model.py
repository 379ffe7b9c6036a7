"""The vehicle as a pybullet multibody, and the terrain as visual-only bodies.

Kinematic tree (planar: x, z, pitch), joint indices in brackets::

    fixed base -> [0] prismatic x -> [1] prismatic z -> [2] revolute y = chassis
    chassis -> [3] front-left long. slider  -> [4] vertical hub -> [5] wheel
    chassis -> [6] front-right long. slider -> [7] vertical hub -> [8] wheel
    chassis -> [9] rear-left vertical hub   -> [10] wheel
    chassis -> [11] rear-right vertical hub -> [12] wheel

The motor's rotor is not a body of its own: its reflected inertia is lumped
into the wheel links and the chassis link's pitch inertia corrected
(:mod:`surrogate.sim.drivetrain`).

Nothing has a collision shape: pybullet's contact solver never acts. Contact
forces (equation 1) and the suspension forces are computed in
:mod:`surrogate.sim.stepper` and applied as joint forces each step.

Sign conventions: x forward, z up; the pitch joint turns about +y, so a
positive joint angle is nose-down (reported pitch is nose-up positive);
a positive wheel rate rolls forward; the front slider coordinate is the
wheel's longitudinal position relative to C_p (<= 0 when the suspension
shortens); the vertical hub coordinate is compression from the droop stop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from surrogate._pybullet import pybullet as p
from surrogate.sim.config import SimConfig
from surrogate.sim.drivetrain import Drivetrain

__all__ = ["VehicleGeometry", "build_vehicle", "build_terrain", "JOINTS"]

JOINTS = {
    "x": 0, "z": 1, "pitch": 2,
    "fl_long": 3, "fl_vert": 4, "fl_wheel": 5,
    "fr_long": 6, "fr_vert": 7, "fr_wheel": 8,
    "rl_vert": 9, "rl_wheel": 10,
    "rr_vert": 11, "rr_wheel": 12,
}
N_JOINTS = len(JOINTS)
# joints read each step (the left side; the right side is its mirror image)
READ_JOINTS = [0, 1, 2, 3, 4, 5, 9, 10]
MASSLESS_KG = 1e-4  # the two planar-guide links carry no physical mass


@dataclass(frozen=True)
class VehicleGeometry:
    """Attachment points (chassis frame, m) and static state derived from the config."""

    front_attach_x_m: float
    front_attach_z_m: float
    rear_attach_x_m: float
    rear_attach_z_m: float
    front_sag_m: float
    rear_sag_m: float
    front_tyre_penetration_m: float
    rear_tyre_penetration_m: float

    @classmethod
    def from_config(cls, cfg: SimConfig, contact_law) -> VehicleGeometry:
        v = cfg.vehicle
        sag_f, sag_r = v.static_sag_m()
        load_f, load_r = v.tyre_loads_n()
        pen_f = contact_law.static_penetration_m(load_f)
        pen_r = contact_law.static_penetration_m(load_r)
        r, h = v.wheel_radius_m, v.cog_height_m
        return cls(
            front_attach_x_m=v.cog_to_front_axle_m,
            front_attach_z_m=(r - pen_f) - h - sag_f,
            rear_attach_x_m=-v.cog_to_rear_axle_m,
            rear_attach_z_m=(r - pen_r) - h - sag_r,
            front_sag_m=sag_f,
            rear_sag_m=sag_r,
            front_tyre_penetration_m=pen_f,
            rear_tyre_penetration_m=pen_r,
        )


_Q_Y_TO_Z = p.getQuaternionFromEuler([math.pi / 2, 0, 0])  # cylinder axis along y


def _visual_shapes(client: int, v, r: float) -> tuple[int, int, int]:
    """The chassis', wheels' and hubs' visual shapes."""
    chassis_vis = p.createVisualShape(
        p.GEOM_BOX,
        halfExtents=[v.chassis_length_m / 2, v.chassis_width_m / 2, v.chassis_height_m / 2],
        rgbaColor=[0.2, 0.4, 0.8, 1.0], physicsClientId=client,
    )
    wheel_vis = p.createVisualShape(
        p.GEOM_CYLINDER, radius=r, length=0.035, rgbaColor=[0.1, 0.1, 0.1, 1.0],
        visualFrameOrientation=_Q_Y_TO_Z, physicsClientId=client,
    )
    hub_vis = p.createVisualShape(
        p.GEOM_BOX, halfExtents=[0.01, 0.01, 0.01], rgbaColor=[0.8, 0.3, 0.1, 1.0],
        physicsClientId=client,
    )
    return chassis_vis, wheel_vis, hub_vis


def build_vehicle(client: int, cfg: SimConfig, geom: VehicleGeometry,
                  visuals: bool = True) -> int:
    """Create the vehicle multibody in ``client`` and return its body id (without
    ``visuals``: no visual shapes, nothing to render, the same dynamics)."""
    v = cfg.vehicle
    r = v.wheel_radius_m
    y = 0.5 * v.track_m
    chassis_vis, wheel_vis, hub_vis = _visual_shapes(client, v, r) if visuals else (-1, -1, -1)
    masses, parents, types, axes, pos, vis = [], [], [], [], [], []

    def link(mass, parent, jtype, axis, position, visual=-1):
        masses.append(mass)
        parents.append(parent)
        types.append(jtype)
        axes.append(axis)
        pos.append(position)
        vis.append(visual)
        return len(masses) - 1  # link index

    X, Z, Y = [1, 0, 0], [0, 0, 1], [0, 1, 0]
    lx = link(MASSLESS_KG, 0, p.JOINT_PRISMATIC, X, [0, 0, 0])
    lz = link(MASSLESS_KG, lx + 1, p.JOINT_PRISMATIC, Z, [0, 0, 0])
    ch = link(v.chassis_mass_kg, lz + 1, p.JOINT_REVOLUTE, Y, [0, 0, 0], chassis_vis)
    for side in (+y, -y):
        sl = link(v.slider_mass_kg, ch + 1, p.JOINT_PRISMATIC, X,
                  [geom.front_attach_x_m, side, geom.front_attach_z_m])
        hb = link(v.hub_mass_kg, sl + 1, p.JOINT_PRISMATIC, Z, [0, 0, 0], hub_vis)
        link(v.wheel_mass_kg, hb + 1, p.JOINT_REVOLUTE, Y, [0, 0, 0], wheel_vis)
    for side in (+y, -y):
        hb = link(v.hub_mass_kg, ch + 1, p.JOINT_PRISMATIC, Z,
                  [geom.rear_attach_x_m, side, geom.rear_attach_z_m], hub_vis)
        link(v.wheel_mass_kg, hb + 1, p.JOINT_REVOLUTE, Y, [0, 0, 0], wheel_vis)
    n = len(masses)
    body = p.createMultiBody(
        baseMass=0.0, baseCollisionShapeIndex=-1, baseVisualShapeIndex=-1,
        basePosition=[0, 0, 0],
        linkMasses=masses, linkCollisionShapeIndices=[-1] * n, linkVisualShapeIndices=vis,
        linkPositions=pos, linkOrientations=[[0, 0, 0, 1]] * n,
        linkInertialFramePositions=[[0, 0, 0]] * n,
        linkInertialFrameOrientations=[[0, 0, 0, 1]] * n,
        linkParentIndices=parents, linkJointTypes=types, linkJointAxis=axes,
        physicsClientId=client,
    )
    tiny = [1e-7] * 3
    drive = Drivetrain(cfg)  # the rotor lumped into the wheels, the chassis corrected
    wheel_i = drive.wheel_link_inertia_kg_m2
    inertia = {
        JOINTS["x"]: tiny, JOINTS["z"]: tiny,
        JOINTS["pitch"]: [drive.chassis_link_inertia_kg_m2] * 3,
    }
    for name in ("fl_long", "fr_long", "fl_vert", "fr_vert", "rl_vert", "rr_vert"):
        inertia[JOINTS[name]] = [1e-6] * 3
    for name in ("fl_wheel", "fr_wheel", "rl_wheel", "rr_wheel"):
        inertia[JOINTS[name]] = [wheel_i, wheel_i, wheel_i]
    # No drag, no joint damping, no velocity clamp (pybullet defaults: 0.04 / 100 rad/s).
    p.changeDynamics(body, -1, linearDamping=0.0, angularDamping=0.0, jointDamping=0.0,
                     maxJointVelocity=1e5, physicsClientId=client)
    for j, diag in inertia.items():
        p.changeDynamics(body, j, linearDamping=0.0, angularDamping=0.0, jointDamping=0.0,
                         maxJointVelocity=1e5, physicsClientId=client)
        # pybullet 3.2.7 ignores localInertiaDiagonal when it is passed together with
        # linearDamping, angularDamping or maxJointVelocity: set it in a call of its own.
        p.changeDynamics(body, j, localInertiaDiagonal=diag, physicsClientId=client)
    # Disable the default velocity motors once; forces are set each step.
    p.setJointMotorControlArray(body, list(range(n)), p.VELOCITY_CONTROL,
                                forces=[0.0] * n, physicsClientId=client)
    return body


def build_terrain(client: int, ho_m: float, x0_m: float, depth_m: float) -> None:
    """Visual-only ground and obstacle (for rendering; contact is analytic)."""
    ground = p.createVisualShape(p.GEOM_BOX, halfExtents=[50, 2, 0.005],
                                 rgbaColor=[0.55, 0.55, 0.5, 1], physicsClientId=client)
    p.createMultiBody(0, -1, ground, basePosition=[0, 0, -0.005], physicsClientId=client)
    if ho_m > 0:
        obs = p.createVisualShape(p.GEOM_BOX, halfExtents=[depth_m / 2, 1.0, ho_m / 2],
                                  rgbaColor=[0.6, 0.35, 0.2, 1], physicsClientId=client)
        p.createMultiBody(0, -1, obs, basePosition=[x0_m + depth_m / 2, 0, ho_m / 2],
                          physicsClientId=client)
