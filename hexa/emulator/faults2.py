"""Fault injection on a Protocol 2.0 line: a :class:`~hexa.faults.FaultInjector` behind
:attr:`Protocol2Chain.faults <hexa.emulator.chain2.Protocol2Chain.faults>`.

The same :class:`~hexa.faults.FaultSpec` as on Protocol 1.0, as an X-series servo would live
it. Each status packet may be corrupted (a flipped bit: its CRC fails), dropped or delayed; a
silenced servo hears and executes everything but answers nothing, and a FAST SYNC READ's
packet is cut short before its block, as the line would carry it. An injected ``overload``
(``overheat``) is what the firmware does after a persistent overload (a hot winding): at
``at_s`` it latches bit 5 (bit 2) of Hardware Error Status and, where its Shutdown mask selects
the bit, turns Torque Enable off — the joint goes limp and every status packet carries the
Alert bit until the master REBOOTs the servo. With ``for_s`` the cause lasts that long: a
servo rebooted within it latches again. The chain never reads a clock: alarms are latched when
a request arrives (or when a time driver calls :meth:`Protocol2Faults.update`, e.g. the
twin's ``advance``). Everything is deterministic from the injector's seed and the requests.
:func:`hexa.emulator.faults.install_faults` installs it on a Protocol 2.0 chain.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from hexa.emulator.line import Reply
from hexa.faults import FaultInjector, InjectedFaults, TimedFault

if TYPE_CHECKING:
    from hexa.emulator.chain2 import Protocol2Chain
    from hexa.emulator.xseries import XSeriesServo

OVERLOAD_BIT = 0x20
OVERHEATING_BIT = 0x04
"""Hardware Error Status bits of the X series (e-Manual, Shutdown)."""
_KINDS = (("overload", OVERLOAD_BIT), ("overheat", OVERHEATING_BIT))


class Protocol2Faults(InjectedFaults):
    """The fault seam of ``chain``, driven by ``injector``; ``alarms`` counts the latches
    per kind."""

    def __init__(self, chain: Protocol2Chain, injector: FaultInjector) -> None:
        super().__init__(injector)
        self.chain = chain
        self._latched: set[tuple[str, int]] = set()
        """(kind, index in the spec) of every fault latched at least once."""

    def silent(self, servo_id: int, now: float) -> bool:
        return self.injector.silent(servo_id, now)

    def update(self, now: float) -> set[int]:
        """Latch every overload/overheat due by ``now``; the ids that latched."""
        latched: set[int] = set()
        elapsed = now - self.injector.t0
        for kind, bit in _KINDS:
            faults: tuple[TimedFault, ...] = getattr(self.spec, kind)
            for index, fault in enumerate(faults):
                if not fault.active(elapsed):
                    continue
                key = (kind, index)
                if key in self._latched and fault.for_s is None:
                    continue  # latched once; a REBOOT cleared it for good
                try:
                    servo = self.chain.servo(fault.id)
                except KeyError:
                    continue
                if servo.get("HARDWARE_ERROR_STATUS") & bit:
                    continue
                self._latch(servo, bit, now)
                self._latched.add(key)
                self.alarms[kind] += 1
                latched.add(fault.id)
        return latched

    @staticmethod
    def _latch(servo: XSeriesServo, bit: int, now: float) -> None:
        servo.set("HARDWARE_ERROR_STATUS", servo.get("HARDWARE_ERROR_STATUS") | bit)
        if servo.get("SHUTDOWN") & bit and servo.get("TORQUE_ENABLE"):
            servo.set("TORQUE_ENABLE", 0)
            if servo.shaft is not None:
                torque = servo.register("TORQUE_ENABLE")
                servo.shaft.on_write(servo, torque.address, torque.size, now)

    def on_reply(self, reply: Reply, now: float) -> Reply | None:
        """The injector's verdict on ``reply`` (``None``: lost on the line)."""
        data, extra_s = self.injector.apply(reply.servo_id, reply.data, now)
        if data is None:
            return None
        return Reply(reply.delay_s + extra_s, data, reply.servo_id)
