"""What the bus talks to: the twin (virtual time), a serial port, or a loopback emulator.

:func:`open_backend` turns the config's ``backend`` section (or a ``port`` override) into a
:class:`Backend`: a transport, plus — on the twin — the world that steps in virtual time and
reports the true trunk pose, falls, IMU samples and foot contacts. Everything above the
transport is the same for all three.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from hexa.kinematics import BodyPose
from hexa.transports.base import Transport
from hexa.transports.registry import build_transport, create_transport, split_spec

SERIAL_TRANSPORTS = frozenset({"serial", "serial-posix", "pyserial-asyncio"})
"""The built-in transports of a serial port (``backend.serial.transport``)."""

if TYPE_CHECKING:
    from hexa.config.models import HexaConfig
    from hexa.emulator.faults import ChainFaults
    from hexa.emulator.faults2 import Protocol2Faults
    from hexa.plugins import PluginManager
    from hexa.sim.imu import ImuSamples
    from hexa.sim.twin import Twin

BackendKind = str
"""``sim`` (the twin), or the name of the transport: ``serial``, ``loopback``, a plugin's."""


def pose_from_quat(position: tuple[float, float, float], quat: tuple[float, ...]) -> BodyPose:
    """A :class:`BodyPose` from a position and a (w, x, y, z) quaternion (ZYX Euler angles)."""
    w, x, y, z = quat
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return BodyPose(position[0], position[1], position[2], roll, pitch, yaw)


@dataclass(frozen=True, slots=True)
class FootTruth:
    """What the twin knows of one foot at an instant."""

    touching: bool
    """A MuJoCo contact between the foot and the ground."""
    clearance_m: float
    """Bottom of the foot above the ground under it [m] (≤ 0: pressed in)."""
    leg_touching: bool = False
    """Another part of the leg (its shin, a servo case) touches the ground."""


_new = object.__new__
_set_touching, _set_clearance, _set_leg_touching = (
    FootTruth.__dict__[name].__set__ for name in ("touching", "clearance_m", "leg_touching"))
"""FootTruth's slot setters: the contact judge asks for every foot swinging down, each tick."""


@dataclass(slots=True)
class Backend:
    """A transport and, on the twin, the simulated world behind it."""

    kind: BackendKind
    transport: Transport
    twin: Twin | None = None
    faults: ChainFaults | Protocol2Faults | None = None
    t0: float = 0.0
    """Loop time at which the twin's world clock reads 0 (set when the robot starts)."""

    @property
    def virtual(self) -> bool:
        """True when the backend needs a virtual-time loop (the twin)."""
        return self.twin is not None

    def advance(self, t: float) -> None:
        """Step the world to loop time ``t`` (the VirtualTimeLoop's advance callback)."""
        twin = self.twin
        if twin is not None:
            world_t = t - self.t0
            twin.world.advance_to(world_t)  # (Twin.advance)
            if self.faults is not None:
                self.faults.update(world_t)

    def trunk_pose(self) -> BodyPose | None:
        """The twin's true trunk pose (world frame), ``None`` on hardware."""
        if self.twin is None:
            return None
        world = self.twin.world
        p = world.trunk_position()
        q = world.trunk_quat()
        return pose_from_quat(
            (float(p[0]), float(p[1]), float(p[2])), tuple(float(v) for v in q)
        )

    def tilt(self) -> float | None:
        """Trunk tilt from vertical [rad] on the twin."""
        return None if self.twin is None else self.twin.world.tilt()

    def fell(self) -> bool:
        """Trunk touched the ground or tilted past 45° (always False without a twin)."""
        return self.twin is not None and self.twin.world.fell

    def foot_truth(self, leg: str, at: float) -> FootTruth | None:
        """Whether ``leg``'s foot touches the ground at loop time ``at`` and how far above it
        it is (the world stepped up to ``at`` first); ``None`` without a twin: the control
        path never sees it, and hardware has no such truth."""
        twin = self.twin
        if twin is None:
            return None
        world = twin.world
        world.advance_to(at - self.t0)  # (Twin.advance)
        truth: FootTruth = _new(FootTruth)  # FootTruth(*world.foot_truth(leg)), slot by slot
        touching, gap, leg_touching = world.foot_truth(leg)
        _set_touching(truth, touching)
        _set_clearance(truth, gap)
        _set_leg_touching(truth, leg_touching)
        return truth

    def foot_distance(self, leg: str, at: float) -> float | None:
        """Smallest distance from ``leg``'s foot to any ground surface at loop time ``at``
        (a block's side included) [m]; ``None`` without a twin."""
        if self.twin is None:
            return None
        self.twin.advance(at - self.t0)
        return self.twin.world.foot_distance(leg)

    def drain_imu(self) -> ImuSamples | None:
        """IMU samples since the last drain (twin only)."""
        return None if self.twin is None else self.twin.world.imu.drain()


def open_backend(
    config: HexaConfig, plugins: PluginManager, *, port: str | None = None
) -> Backend:
    """The backend ``config`` asks for; ``port`` overrides it with a transport spec (a serial
    port, ``loopback[:IDS]`` for an emulator chain with kinematic shafts, or
    ``NAME:PORT`` of any transport plugin, see :mod:`hexa.transports.registry`). Builds the
    twin's model (may take a moment); opens nothing yet."""
    if port is None and config.backend.kind == "sim":
        from hexa.emulator.faults import install_faults
        from hexa.sim.twin import Twin

        twin = Twin(config.robot, config.backend.sim, baudrate=config.bus.baudrate)
        faults: ChainFaults | Protocol2Faults | None = None
        spec = config.faults.to_spec()
        if spec.active:
            faults = install_faults(twin.chain, spec, seed=config.seed)
        return Backend("sim", twin.transport(), twin=twin, faults=faults)
    if port is None:
        serial = config.backend.serial
        transport = build_transport(
            serial.transport, serial.port, config.serial_baudrate, plugins=plugins,
            echo=serial.echo,
        )
        return Backend("serial", transport)
    name, rest = split_spec(port, plugins)
    if name == "serial":  # a device path or URL: the configured serial transport drives it
        transport = build_transport(
            config.backend.serial.transport, rest, config.serial_baudrate, plugins=plugins,
            echo=config.backend.serial.echo,
        )
    elif name in SERIAL_TRANSPORTS:  # NAME:PORT naming a serial transport
        transport = create_transport(
            port, config.serial_baudrate, plugins=plugins, echo=config.backend.serial.echo
        )
        name = "serial"
    else:
        transport = create_transport(port, config.bus.baudrate, plugins=plugins)
    return Backend(name, transport)
