"""What a gait hands its contact detector and its leveling coordinator, and what they return.

A swing-down is cut into ``n_steps = t_des / t_con`` steps (the paper's equation 1). At every
step the gait writes the next interpolated set point, waits for the control tick, and hands a
:class:`SwingDownStep` — set points and the joints read this tick — to its contact detector.
A detector that sees the foot strike returns a :class:`~hexa.events.FootStrike`; the leg stops
there. When every swinging leg has ended its swing (:class:`SwingOutcome`), the gait asks the
:class:`Leveler` to move the trunk over the new footholds.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields
from typing import TYPE_CHECKING, Literal, Protocol, runtime_checkable

from hexa.events import FootStrike
from hexa.kinematics import BodyPose, Vec3

if TYPE_CHECKING:
    from hexa.gaits.context import GaitContext
    from hexa.runtime.control_loop import Tick

Ticks3 = tuple[float, float, float]
"""(coxa, femur, tibia) positions of a three-joint leg in ticks."""
Ticks = tuple[float, ...]
"""Positions of one leg's joints in ticks, from the mount out (any leg kind)."""
THREE_JOINTS = ("coxa", "femur", "tibia")

SwingEnd = Literal["nominal", "strike", "bottom"]
"""How a swing-down ended: reached its nominal foothold (open loop), a foot strike stopped it,
or it reached the bottom of its reach without finding ground."""


@dataclass(frozen=True, slots=True)
class SwingDown:
    """One leg's swing-down as planned: from ``init`` to ``fin`` in ``n_steps`` steps."""

    leg: str
    servo_ids: tuple[int, ...]
    """The leg's servo ids, from the mount out ((coxa, femur, tibia) on three joints)."""
    init: Ticks
    """θ_init of each joint [ticks, unrounded]."""
    fin: Ticks
    """θ_fin of each joint [ticks, unrounded]."""
    n_steps: int
    t_con: float
    """Control period [s]."""
    start_time: float
    """Loop time the swing-down began [s]."""
    joints: tuple[str, ...] = THREE_JOINTS
    """The joint names of :attr:`servo_ids`."""

    def set_point(self, k: int) -> tuple[int, ...]:
        """The rounded set points of step ``k`` (1..n_steps): θ_init + k Δθ."""
        u = k / self.n_steps
        if len(self.init) == 3:
            (a0, a1, a2), (b0, b1, b2) = self.init, self.fin
            return (round(a0 + (b0 - a0) * u), round(a1 + (b1 - a1) * u),
                    round(a2 + (b2 - a2) * u))
        return tuple(round(a + (b - a) * u) for a, b in zip(self.init, self.fin, strict=True))

    @property
    def step_ticks(self) -> Ticks:
        """Δθ of each joint per step: (θ_fin − θ_init) / (t_des / t_con)."""
        return tuple((b - a) / self.n_steps for a, b in zip(self.init, self.fin, strict=True))

    def joint_id(self, joint: str) -> int | None:
        """The servo id of ``joint`` on this leg, None if the leg has no such joint."""
        return self.servo_ids[self.joints.index(joint)] if joint in self.joints else None


@dataclass(frozen=True, slots=True)
class SwingDownStep:
    """Step ``k`` of a swing-down, after its tick: what was commanded and what was read."""

    swing: SwingDown
    k: int
    """1..n_steps."""
    set_points: tuple[int, ...]
    """The leg's set points written by this tick (its joints from the mount out)."""
    positions: Mapping[int, int]
    """Present positions read by this tick, by servo id (only the joints asked for)."""
    time: float
    """Loop time the tick started [s]."""
    written_at: float | None = None
    """Loop time this tick's SYNC WRITE had been sent (:attr:`Tick.written_at`), ``None`` when
    unknown or nothing was written."""
    read_at: Mapping[int, float] = field(default_factory=dict)
    """Loop time each reading's status packet had arrived, by servo id
    (:attr:`Tick.read_at`); a joint without one was read at a time unknown."""
    present: Mapping[str, Mapping[int, int]] = field(default_factory=dict)
    """The other present registers read with the positions (:attr:`Tick.present`: what the
    run's detector asks for in ``registers``), by name, of the joints asked for."""
    tick_read_at: Mapping[int, float] = field(default_factory=dict)
    """Loop time every status packet of the tick had arrived, by servo id — the whole
    :attr:`Tick.read_at`: other legs' reads and the watchdog's liveness reads too. Not this
    step's to judge, but it says when each of this step's READ requests can have gone out
    (after the reply before it: the line is half duplex)."""

    @classmethod
    def of_tick(
        cls, swing: SwingDown, k: int, set_points: tuple[int, ...], tick: Tick,
        reads: Sequence[int],
    ) -> SwingDownStep:
        """Step ``k`` as ``tick`` did it, with the readings (and their times) of ``reads``
        alone: other joints read in the same tick (the watchdog's liveness reads, another
        leg's) are not this swing-down's to judge; their arrival times go to
        :attr:`tick_read_at`."""
        read, at = tick.positions, tick.read_at
        positions = {i: read[i] for i in reads if i in read} if read else {}
        times = {i: at[i] for i in positions if i in at} if positions and at else {}
        present: Mapping[str, Mapping[int, int]] = {}
        if tick.present:
            present = {name: {i: values[i] for i in positions if i in values}
                       for name, values in tick.present.items()}
        if cls is not SwingDownStep:  # a subclass: its own __init__
            return cls(swing, k, set_points, positions, tick.time, tick.written_at, times,
                       present, at)
        step: SwingDownStep = _new(SwingDownStep)  # the frozen __init__'s work, slot by slot
        _set_swing(step, swing)
        _set_k(step, k)
        _set_set_points(step, set_points)
        _set_positions(step, positions)
        _set_time(step, tick.time)
        _set_written_at(step, tick.written_at)
        _set_read_at(step, times)
        _set_present(step, present)
        _set_tick_read_at(step, at)
        return step

    @property
    def leg(self) -> str:
        return self.swing.leg

    def reading(self, joint: Literal["coxa", "femur", "tibia"]) -> int | None:
        """The read position of one of this leg's joints, ``None`` if it was not read."""
        sid = self.swing.joint_id(joint)
        return None if sid is None else self.positions.get(sid)


_new = object.__new__
(_set_swing, _set_k, _set_set_points, _set_positions, _set_time, _set_written_at, _set_read_at,
 _set_present, _set_tick_read_at) = (
    SwingDownStep.__dict__[f.name].__set__ for f in fields(SwingDownStep))
"""The slots' setters, in field order (:meth:`SwingDownStep.of_tick`: one step a swinging
leg a tick, without the frozen ``__init__``'s ``object.__setattr__`` calls)."""


@dataclass(frozen=True, slots=True)
class SwingOutcome:
    """How one leg's swing ended, and where its foot is now (odometry frame)."""

    leg: str
    end: SwingEnd
    foot: Vec3
    steps: int
    """Swing-down steps taken."""
    strike: FootStrike | None = None
    set_points: tuple[int, ...] | None = None
    """The leg's set points when the swing ended."""
    extra: Mapping[str, float] = field(default_factory=dict)


@runtime_checkable
class ContactDetector(Protocol):
    """Decides at each swing-down step whether the foot has struck (role ``contact_detector``).

    One detector serves every leg; per-leg state is keyed by ``swing.leg``.
    """

    def reads(self, leg: str, servo_ids: tuple[int, ...]) -> Sequence[int]:
        """Servo ids to read at every swing-down step of ``leg`` (the paper: the femur)."""
        ...

    def begin(self, swing: SwingDown) -> None:
        """A swing-down of ``swing.leg`` starts (reset its state)."""
        ...

    def step(self, step: SwingDownStep) -> FootStrike | None:
        """The foot strike seen at this step, or ``None`` to keep swinging down."""
        ...


@runtime_checkable
class Leveler(Protocol):
    """Moves the trunk once every swinging leg has ended its swing (role ``leveler``).

    Called by the gait with every leg in stance, holding no joint; it claims them all, moves
    the trunk at t_con and releases them. Returns the trunk pose it reached (odometry frame) and
    publishes :class:`~hexa.events.LevelingDone`.
    """

    async def level(
        self, ctx: GaitContext, outcomes: Sequence[SwingOutcome], *, yaw_step: float
    ) -> BodyPose:
        """Move the trunk into its pose over the footholds; ``yaw_step`` is the turn [rad]
        this shift should add (the gait's turning rate per step)."""
        ...
