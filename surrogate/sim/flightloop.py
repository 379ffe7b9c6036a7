"""The flight law in the step loop: IMU samples, control ticks, zero-order hold.

``FlightHook`` runs a controller's ``flight_law``
(:class:`~surrogate.control.flight.FlightLaw` or anything with its ``reset`` and
``step``) inside ``run_trial``:

- the IMU (``Imu``) takes a sample at every multiple of
  its sample period, the law steps at every multiple of its control period
  (``params.control_period_s``) on the latest delivered sample; both periods are
  whole numbers of simulator ticks (checked by the config);
- the law's command (active flag and torque) is held until its next tick;
- **no step crosses a sample or control instant**: while the law runs, each
  step's policy is capped to the ticks left to the next instant
  (``policy_params``), so the step policy's coarse steps (the
  ground step, and a flight step of ``flight_step_multiple`` base steps, which
  can exceed the control period) end on it. The cap shortens the step that the
  contact forces are computed for — it never truncates a step after its forces
  were solved — so every sample reads the exact state at its instant and every
  command starts exactly at its tick.
"""

from __future__ import annotations

from surrogate.sim.imu import Imu

__all__ = ["FlightHook", "NoFlight", "NEVER"]


#: The next instant of a loop without a flight law: never.
NEVER = 2**62


class NoFlight:
    """No flight law: the step policy as it is, the controller's torque, never active."""

    __slots__ = ("wheel_torque",)
    active = False
    next_instant = NEVER

    def __init__(self, wheel_torque):
        self.wheel_torque = wheel_torque

    @staticmethod
    def update(n_tick, params, *state):
        """The step policy's parameters, unchanged."""
        return params


class FlightHook:
    """One trial's flight law, its IMU and the instants they run at.

    Parameters
    ----------
    law : FlightLaw-like
        ``reset()`` and ``step(pitch, pitch_rate, accel_x, accel_z, wheel_front,
        wheel_rear) -> (active, torque_nm)``; reset here.
    period_s : float
        The law's control period.
    imu : ImuConfig
    trial : Trial
    max_time_s, tick_s, gravity_m_s2 : float
        The run's length, the simulator's tick, gravity.
    controller_torque : callable
        The controller's ``wheel_torque(t_s, climbing, rim_speed_m_s, dt_s)``, asked
        while the law is not active.
    """

    __slots__ = ("law", "imu", "ctrl_ticks", "imu_ticks", "next_ctrl", "next_imu", "reading",
                 "active", "torque_nm", "controller_torque")

    def __init__(self, law, period_s: float, imu, trial, max_time_s: float, tick_s: float,
                 gravity_m_s2: float, controller_torque):
        law.reset()
        self.controller_torque = controller_torque
        self.law = law
        self.imu = Imu(imu, trial, max_time_s, gravity_m_s2)
        self.ctrl_ticks = max(1, int(round(period_s / tick_s)))
        self.imu_ticks = max(1, int(round(self.imu.period_s / tick_s)))
        self.next_ctrl = self.next_imu = 0
        self.reading = None
        self.active, self.torque_nm = False, 0.0

    @property
    def next_instant(self) -> int:
        """The next sample or control instant (ticks): :meth:`tick` is due there."""
        return min(self.next_ctrl, self.next_imu)

    def update(self, n_tick: int, params: tuple, th, thd, vx, vz, wf, wr) -> tuple:
        """At the start of the step at tick ``n_tick``: sample and step the law if due; return
        the step policy's parameters for this step (:meth:`policy_params`)."""
        self.tick(n_tick, th, thd, vx, vz, wf, wr)
        return self.policy_params(params, n_tick)

    def tick(self, n_tick: int, th, thd, vx, vz, wf, wr) -> int:
        """At the start of the step at tick ``n_tick``: sample and step the law if due; return
        the next instant (ticks). Every step must end on or before it."""
        if n_tick >= self.next_imu:
            self.reading = self.imu.sample(th, thd, vx, vz, wf, wr)
            self.next_imu = (n_tick // self.imu_ticks + 1) * self.imu_ticks
        if n_tick >= self.next_ctrl:
            active, tau = self.law.step(*self.reading)
            self.active, self.torque_nm = bool(active), float(tau)
            self.next_ctrl = (n_tick // self.ctrl_ticks + 1) * self.ctrl_ticks
        return min(self.next_ctrl, self.next_imu)

    def wheel_torque(self, t_s: float, climbing: bool, rim_speed_m_s: float,
                     dt_s: float) -> float:
        """The law's held torque while it is active, else the controller's (not asked then)."""
        if self.active:
            return self.torque_nm
        return self.controller_torque(t_s, climbing, rim_speed_m_s, dt_s)

    def policy_params(self, params: tuple, n_tick: int) -> tuple:
        """The step policy's parameters with every step capped to end on the next instant."""
        left = min(self.next_ctrl, self.next_imu) - n_tick
        fine, base, ground, flight = params[:4]
        if left >= max(base, ground, flight):
            return params
        return (fine, min(base, left), min(ground, left), min(flight, left), *params[4:])
