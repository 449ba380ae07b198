"""The simulated world: MuJoCo model and data, stepped with the AX-12A law in every step.

:class:`World` owns the physics. Each step reads the 18 joint angles as ticks, runs the servo
bank's compliance controller (:class:`hexa.servo.ax12.AX12Bank`), applies the drive torques
through the motor actuators, steps MuJoCo, and records an IMU sample when the step starts on an
IMU instant. The back-EMF damping sits in ``dof_damping`` (implicit), refreshed when a servo's
torque switches on or off (:meth:`World.update_damping`). Time is ``steps × physics_dt``, so it
is exact and a run is reproducible bit for bit.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import cast

import mujoco
import numpy as np
from numpy.typing import NDArray

from hexa.config.robot import RobotDescription
from hexa.config.sim import SimConfig
from hexa.kinematics import BodyKinematics
from hexa.servo.ax12 import HEAT_EVERY, AX12Bank
from hexa.servo.law import make_bank
from hexa.servo.xseries import XSeriesBank
from hexa.sim.imu import ImuBuffer
from hexa.sim.model import compile_model
from hexa.sim.stepper import compiled_stepper
from hexa.sim.terrain import Terrain, load_terrain

F64 = NDArray[np.float64]
FALL_TILT = math.radians(45.0)
FOOT_DISTANCE_MAX = 0.05
"""How far :meth:`World.foot_distance` looks for the ground [m]."""


class World:
    """The robot on its terrain, stepped in fixed physics steps (see the module docstring).

    ``terrain`` defaults to the one ``sim.terrain`` names (through the plugin manager).
    """

    def __init__(
        self,
        robot: RobotDescription,
        sim: SimConfig | None = None,
        terrain: Terrain | None = None,
        *,
        compiled: bool = True,
    ) -> None:
        self.robot = robot
        self.sim = sim = sim or SimConfig()
        self.terrain = terrain or load_terrain(sim.terrain.name, sim.terrain.params)
        self.kinematics = BodyKinematics(robot)
        self.rm = compile_model(robot, sim, self.terrain)
        self.model: mujoco.MjModel = self.rm.model
        self.data = mujoco.MjData(self.model)
        self.dt = sim.physics_dt
        self.steps = 0
        n = len(self.rm.servo_ids)
        models = robot.servo_models()
        self.servo_model = models[self.rm.servo_ids[0]]
        """The model whose law every joint follows (one law per robot)."""
        if any(models[i].law != self.servo_model.law for i in self.rm.servo_ids):
            raise ValueError("the twin steps one servo law per robot; its joints mix laws")
        self.law: AX12Bank | XSeriesBank = make_bank(self.servo_model, n, self.dt, sim.servo)
        """The servo law stepped every physics step (its bank of controllers)."""
        if isinstance(self.law, XSeriesBank):
            compiled = False  # the compiled loop carries the AX-12A law only
        self.imu = ImuBuffer(sim.imu_buffer)
        self._decimation = sim.imu_decimation
        self._q = self.data.qpos[self.rm.qpos]
        self._qpos_start = self.rm.qpos.start or 0
        self._qd = self.data.qvel[self.rm.dof]
        self._scale = self.rm.tick_sign * self.rm.ticks_per_rad
        self._pos = self.rm.tick_zero.copy()
        self._speeds = np.zeros(len(self.rm.servo_ids))
        """Servo speeds [ticks/s] for the bank's heating, in place."""
        self._zero = self.rm.tick_zero
        self._ctrl = self.data.ctrl
        self._servo_constants = list(zip(self._zero.tolist(), self.rm.tick_sign.tolist(),
                                         self.rm.tick_rad.tolist(), self._scale.tolist(),
                                         strict=True))
        """Per servo, :meth:`servo_state`'s constants as Python floats (tick zero, sign,
        radians per tick, ticks/s per rad/s)."""
        self._trunk_xpos = self.data.xpos[self.rm.trunk_body]
        """The trunk's row of ``xpos`` (a view: MuJoCo updates it in place)."""
        self._sensordata = self.data.sensordata
        self._gain = self.rm.tick_sign * self.law.drive_torque
        self._imu = (self.rm.imu_quat, self.rm.imu_gyro, self.rm.imu_acc)
        q, g, a = self._imu
        contiguous = q.stop == g.start and g.stop == a.start and a.stop - q.start == 10
        self._imu_block = self._sensordata[q.start : a.stop] if contiguous else None
        """The IMU's sensor values as one view when MuJoCo laid them out back to back."""
        self._stepper = (
            compiled_stepper(
                self.model, self.data, dt=self.dt, decimation=self._decimation,
                heat_every=HEAT_EVERY, imu_block=self._imu_block, bank=self.bank, imu=self.imu,
                joints=(self._q, self._scale, self._zero, self._pos, self._gain),
            )
            if compiled
            else None
        )
        """The compiled physics loop (:mod:`hexa.sim.stepper`), ``None``: steps in Python."""
        self._stepper_bank = cast(AX12Bank, self.law)
        """The bank the compiled loop steps (an AX-12A bank wherever there is the loop)."""
        self._leg_geoms = [
            frozenset(g for g in range(self.model.ngeom)
                      if (self.model.geom(g).name or "").startswith(f"{leg}_")) - {foot}
            for leg, foot in zip(self.rm.legs, self.rm.foot_geoms, strict=True)
        ]
        """Per leg, its geoms other than the foot (links, servo cases)."""
        self._ground_geoms = tuple(int(g) for g in range(self.model.ngeom)
                                   if not self.rm.robot_geoms[g])
        """Every geom of the terrain (floor, blocks)."""
        self._leg_index = {leg: i for i, leg in enumerate(self.rm.legs)}
        self._foot_radius = [float(self.model.geom_size[f][0]) for f in self.rm.foot_geoms]
        self._robot_flags = [bool(v) for v in self.rm.robot_geoms]
        self._geom_xpos = self.data.geom_xpos
        self._grounded_geoms: frozenset[int] = frozenset()
        self._grounded_at = -1
        """:meth:`_grounded`'s geoms and the physics step they are of (-1: none yet)."""
        """:attr:`foot_truth`'s constants: leg index, foot sphere radius, robot geom or not."""
        self.stance_ticks = self._stance_ticks()
        """Stance set points in servo order."""
        self.place(self.stance_ticks)
        self.hold(self.stance_ticks, torque=False)

    @property
    def bank(self) -> AX12Bank:
        """The AX-12A law's bank (the compiled loop and the AX twin's shaft use it);
        ``TypeError`` for a robot of another law — use :attr:`law`."""
        law = self.law
        if type(law) is not AX12Bank:
            raise TypeError(f"the {self.servo_model.title}'s law has no AX-12A bank")
        return law

    # -- set-up -----------------------------------------------------------------------------

    def _stance_ticks(self) -> F64:
        by_id = self.kinematics.stance_ticks()
        return np.array([float(by_id[i]) for i in self.rm.servo_ids])

    def place(self, ticks: Sequence[float] | F64) -> None:
        """Reset the state: trunk at its spawn pose, at rest, joints at ``ticks`` (servo
        order); set points start there too."""
        d = self.data
        mujoco.mj_resetData(self.model, d)
        self._q[:] = self.rm.angles(np.asarray(ticks, dtype=np.float64))
        mujoco.mj_forward(self.model, d)
        self.law.setpoint[:] = ticks
        self.steps = 0
        self._grounded_at = -1
        self.imu.clear()

    def hold(self, goals: Sequence[float] | F64, *, torque: bool = True) -> None:
        """Command every servo directly (no bus): goal ticks and torque on/off, datasheet
        defaults for the rest. For tests and tools; the twin goes through servo registers."""
        table = self.servo_model.table
        image = table.defaults()
        goal_reg, torque_reg = table.GOAL_POSITION, table.TORQUE_ENABLE
        span = slice(goal_reg.address, goal_reg.address + goal_reg.size)
        for i, goal in enumerate(goals):
            image[span] = round(goal).to_bytes(goal_reg.size, "little")
            image[torque_reg.address] = int(torque)
            self.law.load(i, image)
            self.law.hold(i, float(self.positions()[i]))
        self.update_damping()

    def update_damping(self) -> None:
        """Joint damping = back-EMF (driven servos) + gearbox viscous friction."""
        b = self.law
        damping = np.where(b.enabled, b.damping, 0.0) + self.sim.servo.viscous_friction
        self.model.dof_damping[self.rm.dof] = damping

    # -- stepping ---------------------------------------------------------------------------

    @property
    def time(self) -> float:
        """Simulated seconds since :meth:`place` (or :meth:`reset_clock`)."""
        return self.steps * self.dt

    def reset_clock(self) -> None:
        """Call the present instant t = 0 (after settling), keeping the state."""
        self.steps = 0
        self._grounded_at = -1
        self.data.time = 0.0
        self.imu.clear()

    def step(self) -> None:
        """One physics step with the servo law."""
        pos = self._pos
        np.multiply(self._q, self._scale, out=pos)
        pos += self._zero
        np.multiply(self.law.control(pos), self._gain, out=self._ctrl)
        mujoco.mj_step(self.model, self.data)
        k = self.steps
        self.steps = k + 1
        if k % self._decimation == 0:
            block = self._imu_block
            if block is not None:
                self.imu.record_block(k * self.dt, block)
            else:
                sd = self._sensordata
                q, g, a = self._imu
                self.imu.record(k * self.dt, sd[q], sd[g], sd[a])
        if self.steps % HEAT_EVERY == 0:
            self.law.heat(self.speeds(), HEAT_EVERY * self.dt)

    @property
    def compiled(self) -> bool:
        """:meth:`advance_to` steps through the compiled loop (:mod:`hexa.sim.stepper`)."""
        return self._stepper is not None

    def advance_to(self, t: float) -> None:
        """Step while the world's time is before ``t`` (it ends at most one step past)."""
        target = math.ceil(t / self.dt - 1e-9)
        stepper = self._stepper
        if stepper is None:
            step = self.step
            for _ in range(target - self.steps):
                step()
            return
        bank = self._stepper_bank
        while self.steps < target:
            steps = self.steps + stepper.run(
                target - self.steps, self.steps, bank._profiled, bank._any_wheel
            )
            self.steps = steps
            if steps % HEAT_EVERY == 0:
                bank.heat(np.multiply(self._qd, self._scale, out=self._speeds),
                          HEAT_EVERY * self.dt)  # (speeds(), into a buffer)

    # -- measurements -----------------------------------------------------------------------

    def positions(self) -> F64:
        """Servo shaft positions [ticks, unrounded], servo order."""
        return np.asarray(self.rm.ticks(self.data.qpos), dtype=np.float64)

    def servo_state(self, i: int) -> tuple[float, float]:
        """Servo ``i``'s shaft position [ticks] and speed [ticks/s]: element ``i`` of
        :meth:`positions` and :meth:`speeds`, computed alone (the same arithmetic)."""
        # (item(): the element as a Python float, without a numpy scalar; _q: the live view
        # of the servos' qpos; the constants: rm.tick_zero, tick_sign, tick_rad and _scale)
        zero, sign, rad, scale = self._servo_constants[i]
        return zero + sign * self._q.item(i) / rad, self._qd.item(i) * scale

    def speeds(self) -> F64:
        """Servo shaft speeds [ticks/s], + toward larger ticks."""
        return np.asarray(self._qd * self._scale, dtype=np.float64)

    def trunk_position(self) -> F64:
        return np.array(self.data.xpos[self.rm.trunk_body])

    def trunk_xy(self) -> tuple[float, float]:
        """The trunk's x and y [m]: the first two of :meth:`trunk_position`, without an array."""
        position = self._trunk_xpos
        return position.item(0), position.item(1)

    def trunk_quat(self) -> F64:
        """Trunk orientation (w, x, y, z)."""
        return np.array(self.data.xquat[self.rm.trunk_body])

    def tilt(self) -> float:
        """Angle between the trunk's z axis and the vertical [rad]."""
        zz = float(self.data.xmat[self.rm.trunk_body][8])
        return math.acos(max(-1.0, min(1.0, zz)))

    def trunk_height(self) -> float:
        """Trunk centre above the ground under it [m]."""
        x, y, z = self.data.xpos[self.rm.trunk_body]
        return float(z) - self.terrain.height_at(float(x), float(y))

    def _ground_contacts(self) -> list[tuple[int, int]]:
        """(robot geom, ground geom) of every active contact with the ground."""
        robot = self._robot_flags
        pairs = []
        for g1, g2 in self.data.contact.geom.tolist():  # (geom1, geom2) of each contact
            if robot[g1] != robot[g2]:
                pairs.append((g1, g2) if robot[g1] else (g2, g1))
        return pairs

    def foot_contacts(self) -> dict[str, bool]:
        """Leg name → its foot touches the ground."""
        touching = {g for g, _ in self._ground_contacts()}
        return {leg: g in touching for leg, g in zip(self.rm.legs, self.rm.foot_geoms, strict=True)}

    def foot_truth(self, leg: str) -> tuple[bool, float, bool]:
        """Whether ``leg``'s foot touches the ground (a MuJoCo contact of its foot sphere with a
        ground geom); the gap from the bottom of its sphere down to the ground under its centre
        [m] (the terrain's height there; ≤ 0 when pressed in); and whether another part of the
        leg (its shin, a servo case) touches the ground."""
        i = self._leg_index[leg]
        foot = self.rm.foot_geoms[i]
        x, y, z = self._geom_xpos[foot].tolist()
        gap = z - self._foot_radius[i] - self.terrain.height_at(x, y)
        grounded = self._grounded()
        return foot in grounded, gap, not self._leg_geoms[i].isdisjoint(grounded)

    def _grounded(self) -> frozenset[int]:
        """The robot geoms in contact with a ground geom (MuJoCo's contacts), found once per
        physics step: every leg's :meth:`foot_truth` of a tick asks."""
        if self._grounded_at == self.steps:
            return self._grounded_geoms
        robot = self._robot_flags
        grounded = frozenset([g1 if robot[g1] else g2  # (geom1, geom2) of each contact
                              for g1, g2 in self.data.contact.geom.tolist()
                              if robot[g1] != robot[g2]])
        self._grounded_geoms = grounded
        self._grounded_at = self.steps
        return grounded

    def foot_distance(self, leg: str, within: float = FOOT_DISTANCE_MAX) -> float:
        """Smallest distance from ``leg``'s foot sphere to any ground surface [m] — a block's
        top, its side, the floor (≤ 0 when touching or pressed in); ``within`` when farther
        (MuJoCo's ``mj_geomDistance``)."""
        foot = self.rm.foot_geoms[self._leg_index[leg]]
        best = within
        for g in self._ground_geoms:
            best = min(best, mujoco.mj_geomDistance(self.model, self.data, foot, g, within, None))
        return float(best)

    @property
    def fell(self) -> bool:
        """The trunk touches the ground or tilts more than 45°."""
        if self.tilt() > FALL_TILT:
            return True
        return any(g == self.rm.trunk_geom for g, _ in self._ground_contacts())

    def servo_index(self) -> Mapping[int, int]:
        """Servo id → index in the bank's arrays."""
        return {sid: i for i, sid in enumerate(self.rm.servo_ids)}
