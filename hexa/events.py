"""Typed events and the in-process event bus that carries them.

Events are small frozen dataclasses stamped with the loop clock's time (:func:`hexa.clock.now`).
The :class:`EventBus` fans each published event out to every matching subscription, memory-stream
style: :meth:`EventBus.publish` never blocks (each subscription has its own bounded buffer that
drops its *oldest* event when full, and counts the drop), and a subscription is an async iterator
that ends cleanly once it or the bus is closed and its buffer has drained. Waiting is
cancellation-safe: cancelling a task blocked in ``async for`` loses no event.

Per-tick traffic (strikes, phases) travels here; pluggy hooks are for set-up and reporting only.
"""

from __future__ import annotations

import asyncio
import dataclasses
from collections import deque
from collections.abc import AsyncIterator, Callable
from dataclasses import dataclass
from types import TracebackType
from typing import Any, Generic, Literal, TypeVar, overload

from hexa.errors import HexaError

Phase = Literal["stance", "swing_up", "swing_forward", "swing_down"]
PHASES: tuple[Phase, ...] = ("stance", "swing_up", "swing_forward", "swing_down")


@dataclass(frozen=True, slots=True, kw_only=True)
class Event:
    """Base of every event; ``time`` is loop-clock seconds (virtual time on the twin).

    Every event is keyword-only: ``FootStrike(time=t, leg="lf", ...)``.
    """

    time: float

    @property
    def type_name(self) -> str:
        """The event's class name, e.g. ``"FootStrike"`` (the ``type`` key of :meth:`as_dict`)."""
        return type(self).__name__

    def as_dict(self) -> dict[str, Any]:
        """A JSON-friendly dict with the event's ``type`` and fields."""
        return {"type": self.type_name, **dataclasses.asdict(self)}


@dataclass(frozen=True, slots=True, kw_only=True)
class StrikeTruth:
    """What the twin knew of a foot when its strike was decided
    (:mod:`hexa.runtime.contact_truth`)."""

    true: bool
    """The foot touched the ground, or was at most a few mm from it (``NEAR_M``) — from any
    ground surface, a block's side included."""
    touching: bool
    """A MuJoCo contact between the foot and the ground."""
    clearance_m: float
    """Bottom of the foot above the ground under it [m] (≤ 0: pressed in)."""
    delay_ms: float | None
    """First touch in this swing-down → strike decided [ms]; ``None`` when it had not touched."""
    leg_touching: bool = False
    """Another part of the leg — its shin on a block's edge — touched the ground (the joint was
    held back, but not by the foot: the strike is still false when the foot was in the air)."""
    touched_before: bool = False
    """The foot had touched the ground earlier in this swing-down (a false strike with it: the
    foot touched a block's edge and slid off before the strike was decided)."""
    distance_m: float | None = None
    """Smallest distance from the foot to any ground surface [m] (≤ 0: touching; capped at a
    few cm); beside a block it is the gap to the block's side, where ``clearance_m`` is the
    height above the lower ground under the foot."""


@dataclass(frozen=True, slots=True, kw_only=True)
class FootStrike(Event):
    """A leg's contact detector fired: |expected − read| exceeded the threshold."""

    leg: str
    servo_id: int
    position: float
    """The joint's read position [ticks]."""
    expected: float
    """Where the detector expected the joint to be [ticks]."""
    error: float
    """|expected − position| [ticks]."""
    threshold: float
    """ε [ticks]."""
    truth: StrikeTruth | None = None
    """The twin's truth about this strike, attached as it is published; ``None`` on hardware."""


@dataclass(frozen=True, slots=True, kw_only=True)
class PhaseChange(Event):
    """A leg entered a phase of its step cycle."""

    leg: str
    phase: Phase


@dataclass(frozen=True, slots=True, kw_only=True)
class NoGround(Event):
    """A swinging leg reached the bottom of its reach without striking ground."""

    leg: str


@dataclass(frozen=True, slots=True, kw_only=True)
class LevelingDone(Event):
    """The trunk reached its leveled pose (x, y, z [m], roll, pitch, yaw [rad], world frame)."""

    pose: tuple[float, float, float, float, float, float]


@dataclass(frozen=True, slots=True, kw_only=True)
class GaitCycle(Event):
    """A full gait cycle (every leg swung once) completed; ``cycle`` counts from 1."""

    cycle: int


FaultKind = Literal[
    "timeout", "corrupt", "silent", "overload", "overheat", "voltage", "port", "stall", "no_ground",
    "recovered",
]


@dataclass(frozen=True, slots=True, kw_only=True)
class Fault(Event):
    """Something went wrong; ``persistent`` faults bring a safe stop."""

    kind: FaultKind
    servo_id: int | None
    leg: str | None
    message: str
    persistent: bool = False


@dataclass(frozen=True, slots=True, kw_only=True)
class CommandLimited(Event):
    """A command was beyond the legs' reach and was scaled down to what fits.

    ``command`` is "velocity" (vx [m/s], vy [m/s], yaw rate [deg/s]) or "body_pose"
    (x, y, z [m], roll, pitch, yaw [rad]); ``requested`` and ``applied`` in those units."""

    command: Literal["velocity", "body_pose"]
    requested: tuple[float, ...]
    applied: tuple[float, ...]
    reason: str


@dataclass(frozen=True, slots=True, kw_only=True)
class RunStarted(Event):
    """A run began (gait name and its configuration summary)."""

    gait: str


@dataclass(frozen=True, slots=True, kw_only=True)
class RunStopped(Event):
    """A run ended: ``reason`` is "done", "interrupted", "fault" or "fell"."""

    reason: str
    message: str = ""


E = TypeVar("E", bound=Event)


class EventBusClosed(HexaError):
    """An event was published on a bus that has been closed."""


class Subscription(Generic[E]):
    """One subscriber's view of the bus: an async iterator over matching events.

    Use as ``with bus.subscribe(FootStrike) as strikes: async for s in strikes: ...``; leaving
    the ``with`` (or :meth:`close`) unsubscribes. :meth:`drain` takes what is buffered without
    waiting, for a control loop that polls once per tick.
    """

    __slots__ = ("_buffer", "_bus", "_closed", "_waiter", "dropped", "types")

    def __init__(self, bus: EventBus, types: tuple[type[E], ...], maxsize: int) -> None:
        if maxsize < 1:
            raise ValueError(f"maxsize must be at least 1, got {maxsize}")
        self._bus = bus
        self.types = types
        self._buffer: deque[E] = deque(maxlen=maxsize)
        self._waiter: asyncio.Future[None] | None = None
        self._closed = False
        self.dropped = 0
        """Events lost because this subscriber's buffer was full."""

    @property
    def closed(self) -> bool:
        return self._closed

    def __len__(self) -> int:
        return len(self._buffer)

    def _offer(self, event: Event) -> bool:
        if self._closed or not isinstance(event, self.types):
            return False
        if len(self._buffer) == self._buffer.maxlen:
            self.dropped += 1
        self._buffer.append(event)
        self._wake()
        return True

    def _wake(self) -> None:
        if self._waiter is not None and not self._waiter.done():
            self._waiter.set_result(None)

    def close(self) -> None:
        """Unsubscribe; iteration ends once the buffered events are consumed."""
        if not self._closed:
            self._closed = True
            self._bus._unsubscribe(self)
            self._wake()

    def drain(self) -> list[E]:
        """Every buffered event, oldest first, without waiting."""
        out = list(self._buffer)
        self._buffer.clear()
        return out

    async def receive(self) -> E:
        """The next event; raises StopAsyncIteration once closed and drained."""
        while not self._buffer:
            if self._closed:
                raise StopAsyncIteration
            self._waiter = asyncio.get_running_loop().create_future()
            try:
                await self._waiter
            finally:
                self._waiter = None
        return self._buffer.popleft()

    def __aiter__(self) -> AsyncIterator[E]:
        return self

    async def __anext__(self) -> E:
        return await self.receive()

    def __enter__(self) -> Subscription[E]:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()


class EventBus:
    """Fan-out of events to subscriptions; single event loop, not thread-safe.

    ``maxsize`` is the default per-subscription buffer. Closing the bus closes every
    subscription (each still yields what it had buffered); publishing afterwards raises
    :class:`EventBusClosed`.
    """

    def __init__(self, maxsize: int = 1024) -> None:
        self.maxsize = maxsize
        self._subs: list[Subscription[Any]] = []
        self._taps: tuple[Callable[[Event], None], ...] = ()
        self._closed = False
        self.published = 0

    @property
    def closed(self) -> bool:
        return self._closed

    @property
    def subscribers(self) -> int:
        return len(self._subs)

    @overload
    def subscribe(self, *, maxsize: int | None = None) -> Subscription[Event]: ...

    @overload
    def subscribe(self, *types: type[E], maxsize: int | None = None) -> Subscription[E]: ...

    def subscribe(self, *types: type[Any], maxsize: int | None = None) -> Subscription[Any]:
        """A subscription to events of the given types (and their subclasses); none = all."""
        if self._closed:
            raise EventBusClosed("cannot subscribe to a closed event bus")
        chosen: tuple[type[Any], ...] = types or (Event,)
        size = self.maxsize if maxsize is None else maxsize
        sub: Subscription[Any] = Subscription(self, chosen, size)
        self._subs.append(sub)
        return sub

    def publish(self, event: Event) -> int:
        """Deliver ``event`` to every matching subscription without blocking; returns how
        many received it."""
        if self._closed:
            raise EventBusClosed(f"cannot publish {event.type_name} on a closed event bus")
        self.published += 1
        for tap in self._taps:
            tap(event)
        return sum(sub._offer(event) for sub in tuple(self._subs))

    def add_tap(self, tap: Callable[[Event], None]) -> Callable[[], None]:
        """Call ``tap(event)`` synchronously on every publish (a logger, a live view); returns
        the function that removes it. A tap must not block or publish."""
        self._taps = (*self._taps, tap)

        def remove() -> None:
            self._taps = tuple(t for t in self._taps if t is not tap)

        return remove

    def _unsubscribe(self, sub: Subscription[Any]) -> None:
        if sub in self._subs:
            self._subs.remove(sub)

    def close(self) -> None:
        """Close the bus and end every subscription after its buffer drains."""
        self._closed = True
        for sub in tuple(self._subs):
            sub.close()

    async def __aenter__(self) -> EventBus:
        return self

    async def __aexit__(self, *exc: object) -> None:
        self.close()
