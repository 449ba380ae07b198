"""Fault injection shared by the emulator and the twin: one spec, from config or command line.

A :class:`FaultSpec` says what goes wrong; a :class:`FaultInjector` applies it to each status
reply a servo is about to send (corrupt bits, drop it, delay it, or stay silent from a time on)
and tells the servo model when to report overload or overheating. Randomness comes from one
seeded generator, so a faulty twin run is as deterministic as a healthy one.
"""

from __future__ import annotations

import random
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

from hexa.errors import ConfigError
from hexa.protocol.errors import ErrorFlag


@dataclass(frozen=True, slots=True)
class TimedFault:
    """A fault that starts at ``at_s`` seconds into the run for servo ``id`` and lasts
    ``for_s`` seconds (``None``: to the end of the run)."""

    id: int
    at_s: float
    for_s: float | None = None

    def __post_init__(self) -> None:
        if self.for_s is not None and self.for_s <= 0:
            raise ConfigError(f"must be positive, got {self.for_s}", field="faults.for_s")

    def active(self, elapsed: float) -> bool:
        """Whether the fault holds ``elapsed`` seconds into the run."""
        if elapsed < self.at_s:
            return False
        return self.for_s is None or elapsed < self.at_s + self.for_s


@dataclass(frozen=True, slots=True)
class FaultSpec:
    corrupt_rate: float = 0.0
    """Probability that a reply has one or more bits flipped."""
    drop_rate: float = 0.0
    """Probability that a whole reply is lost."""
    delay_ms: float = 0.0
    """Extra delay added to every reply."""
    silence: tuple[TimedFault, ...] = ()
    overload: tuple[TimedFault, ...] = ()
    overheat: tuple[TimedFault, ...] = ()

    def __post_init__(self) -> None:
        for name in ("corrupt_rate", "drop_rate"):
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise ConfigError(f"must be within 0..1, got {value}", field=f"faults.{name}")
        if self.delay_ms < 0:
            raise ConfigError(f"must not be negative, got {self.delay_ms}", field="faults.delay_ms")

    @property
    def active(self) -> bool:
        return bool(
            self.corrupt_rate or self.drop_rate or self.delay_ms
            or self.silence or self.overload or self.overheat
        )

    @classmethod
    def parse(cls, text: str) -> FaultSpec:
        """Parse the command-line form ``corrupt=0.02,drop=0.01,delay=1,silence=5@3.0``.

        ``silence``, ``overload`` and ``overheat`` take ``ID@SECONDS`` (or ``ID@SECONDS+FOR``:
        lasting ``FOR`` seconds) and may repeat.
        """
        rates: dict[str, float] = {}
        timed: dict[str, list[TimedFault]] = {"silence": [], "overload": [], "overheat": []}
        keys = {"corrupt": "corrupt_rate", "drop": "drop_rate", "delay": "delay_ms"}
        for item in filter(None, (part.strip() for part in text.split(","))):
            name, sep, value = item.partition("=")
            if not sep:
                raise ConfigError(f"{item!r} is not NAME=VALUE", field="--faults")
            try:
                if name in keys:
                    rates[keys[name]] = float(value)
                elif name in timed:
                    sid, at, when = value.partition("@")
                    start, plus, length = when.partition("+")
                    timed[name].append(TimedFault(
                        int(sid), float(start) if at else 0.0,
                        float(length) if plus else None))
                else:
                    known = ", ".join([*keys, *timed])
                    raise ConfigError(f"unknown fault {name!r} (known: {known})", field="--faults")
            except ValueError:
                raise ConfigError(f"bad value in {item!r}", field="--faults") from None
        return cls(
            silence=tuple(timed["silence"]), overload=tuple(timed["overload"]),
            overheat=tuple(timed["overheat"]), **rates,
        )

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any] | Any) -> FaultSpec:
        """Build from a config section (a mapping or an object with the same attributes)."""
        def get(name: str, default: Any) -> Any:
            if isinstance(data, Mapping):
                return data.get(name, default)
            return getattr(data, name, default)

        def timed(name: str) -> tuple[TimedFault, ...]:
            out = []
            for entry in get(name, ()) or ():
                if isinstance(entry, Mapping):
                    sid, at, length = entry["id"], entry["at_s"], entry.get("for_s")
                else:
                    sid, at, length = entry.id, entry.at_s, getattr(entry, "for_s", None)
                out.append(TimedFault(int(sid), float(at),
                                      None if length is None else float(length)))
            return tuple(out)

        return cls(
            corrupt_rate=float(get("corrupt_rate", 0.0)),
            drop_rate=float(get("drop_rate", 0.0)),
            delay_ms=float(get("delay_ms", 0.0)),
            silence=timed("silence"), overload=timed("overload"), overheat=timed("overheat"),
        )

    def check_ids(self, ids: Iterable[int]) -> None:
        """Raise ConfigError naming the field when a fault names a servo not on the bus."""
        known = set(ids)
        for name in ("silence", "overload", "overheat"):
            for i, fault in enumerate(getattr(self, name)):
                if fault.id not in known:
                    raise ConfigError(
                        f"servo {fault.id} is not on the bus", field=f"faults.{name}[{i}].id"
                    )


@dataclass(slots=True)
class FaultInjector:
    """Applies a :class:`FaultSpec` to replies, deterministically from ``seed``.

    ``t0`` is the time (on the emulator's clock) that ``at_s`` counts from.
    """

    spec: FaultSpec
    seed: int = 0
    t0: float = 0.0
    injected: dict[str, int] = field(default_factory=lambda: {"corrupt": 0, "drop": 0, "silent": 0})
    _rng: random.Random = field(init=False)

    def __post_init__(self) -> None:
        self._rng = random.Random(self.seed)

    def _started(self, faults: tuple[TimedFault, ...], servo_id: int, now: float) -> bool:
        """Whether one of ``faults`` holds for ``servo_id`` at ``now`` (within its window)."""
        elapsed = now - self.t0
        return any(f.id == servo_id and f.active(elapsed) for f in faults)

    def silent(self, servo_id: int, now: float) -> bool:
        return self._started(self.spec.silence, servo_id, now)

    def overloaded(self, servo_id: int, now: float) -> bool:
        return self._started(self.spec.overload, servo_id, now)

    def overheated(self, servo_id: int, now: float) -> bool:
        return self._started(self.spec.overheat, servo_id, now)

    def alarm_bits(self, servo_id: int, now: float) -> int:
        """The hardware error bits (OVERLOAD, OVERHEATING) injected on ``servo_id`` by ``now``."""
        bits = 0
        if self.overloaded(servo_id, now):
            bits |= ErrorFlag.OVERLOAD
        if self.overheated(servo_id, now):
            bits |= ErrorFlag.OVERHEATING
        return int(bits)

    def apply(self, servo_id: int, reply: bytes, now: float) -> tuple[bytes | None, float]:
        """The reply as it reaches the wire (``None`` if lost) and the extra delay in seconds."""
        if self.silent(servo_id, now):
            self.injected["silent"] += 1
            return None, 0.0
        spec = self.spec
        if spec.drop_rate and self._rng.random() < spec.drop_rate:
            self.injected["drop"] += 1
            return None, 0.0
        if spec.corrupt_rate and self._rng.random() < spec.corrupt_rate:
            self.injected["corrupt"] += 1
            data = bytearray(reply)
            # flip one bit past the header so the packet still frames but fails its checksum
            pos = self._rng.randrange(2, len(data))
            data[pos] ^= 1 << self._rng.randrange(8)
            reply = bytes(data)
        return reply, spec.delay_ms / 1e3


class InjectedFaults:
    """What a line's fault seam shares, whatever its protocol: the ``injector`` it applies
    and its counts (``alarms``: per kind, ``"overload"`` and ``"overheat"``, the alarms
    raised on servos)."""

    def __init__(self, injector: FaultInjector) -> None:
        self.injector = injector
        self.alarms: dict[str, int] = {"overload": 0, "overheat": 0}

    @property
    def spec(self) -> FaultSpec:
        return self.injector.spec

    @property
    def injected(self) -> dict[str, int]:
        """Replies corrupted, dropped and swallowed by silence, plus alarms raised."""
        return {**self.injector.injected, **self.alarms}

