"""Fault injection in the emulated chain: a :class:`~hexa.faults.FaultInjector` behind
:attr:`ServoChain.faults <hexa.emulator.chain.ServoChain.faults>`.

Per reply, the injector decides: corrupt a bit, drop it, delay it, or (from a servo's
``silence`` time on) never send it. Overload and overheating are raised *on the servo* from
their ``at_s`` on (for ``for_s`` where given: then the bit clears, the load gone), through
:meth:`EmulatedServo.set_alarm`, so the servo itself reports them in every status packet's error
byte and its Shutdown mask zeroes Torque Limit, as on the real AX-12A.
The chain never reads a clock: alarms are raised when a reply passes (or when a time driver
calls :meth:`ChainFaults.update`, e.g. the twin's ``advance``). Everything is deterministic
from the injector's seed and the request sequence.

A silenced servo still hears and executes instructions; only its replies are lost (a broken
return path, the common failure of a daisy-chained bus).
"""

from __future__ import annotations

import time
from typing import overload

from hexa.emulator.chain import ServoChain
from hexa.emulator.chain2 import Protocol2Chain
from hexa.emulator.faults2 import Protocol2Faults
from hexa.emulator.framing import Frame
from hexa.emulator.line import Reply
from hexa.emulator.servo import HARDWARE_ERRORS, EmulatedServo
from hexa.errors import ConfigError
from hexa.faults import FaultInjector, FaultSpec, InjectedFaults
from hexa.protocol.control_table import AX12A
from hexa.protocol.errors import ErrorFlag
from hexa.protocol.instructions import Instruction
from hexa.protocol.packet import checksum

_TORQUE_LIMIT = AX12A["TORQUE_LIMIT"]
_KIND_BITS = {"overload": int(ErrorFlag.OVERLOAD), "overheat": int(ErrorFlag.OVERHEATING)}
_SIDE_EFFECT_FREE = (Instruction.PING, Instruction.READ)


class ChainFaults(InjectedFaults):
    """The :class:`~hexa.emulator.chain.ReplyFaults` of ``chain``, driven by ``injector``.

    ``alarms`` counts, per kind (``"overload"``, ``"overheat"``), the servos it raised.
    """

    def __init__(self, chain: ServoChain, injector: FaultInjector) -> None:
        super().__init__(injector)
        self.chain = chain
        self._raised: set[tuple[str, int]] = set()

    def update(self, now: float) -> set[int]:
        """Raise every overload/overheat due by ``now``; the ids whose alarm bits changed.

        Re-asserts injected bits a shaft model may have cleared. When a Shutdown bit zeroes
        Torque Limit, the servo's shaft model is told, so the joint goes limp at once.
        """
        changed: set[int] = set()
        spec = self.injector.spec
        elapsed = now - self.injector.t0
        ended: dict[int, int] = {}
        for kind, faults in (("overload", spec.overload), ("overheat", spec.overheat)):
            for fault in faults:
                if elapsed < fault.at_s:
                    continue
                try:
                    servo = self.chain.servo(fault.id)
                except KeyError:
                    continue
                if not fault.active(elapsed):  # its window is over: the load went
                    ended[fault.id] = ended.get(fault.id, 0) | _KIND_BITS[kind]
                    continue
                if self._assert_alarm(servo, self.injector.alarm_bits(fault.id, now), now):
                    changed.add(fault.id)
                if (kind, fault.id) not in self._raised:
                    self._raised.add((kind, fault.id))
                    self.alarms[kind] += 1
        for sid, bits in ended.items():
            servo = self.chain.servo(sid)
            gone = bits & ~self.injector.alarm_bits(sid, now) & servo.error_state()
            if gone:
                servo.set_alarm(servo.error_state() & HARDWARE_ERRORS & ~gone)
                changed.add(sid)
        return changed

    def on_reply(
        self, servo: EmulatedServo, frame: Frame, reply: Reply, now: float
    ) -> Reply | None:
        """Apply alarms due by ``now``, then the injector's verdict on ``reply``."""
        servo_id = reply.servo_id if reply.servo_id >= 0 else servo.id
        if servo_id in self.update(now):
            reply = _refreshed(servo, frame, reply, now)
        data, extra_s = self.injector.apply(servo_id, reply.data, now)
        if data is None:
            return None
        return Reply(reply.delay_s + extra_s, data, servo_id)

    @staticmethod
    def _assert_alarm(servo: EmulatedServo, bits: int, now: float) -> bool:
        current = servo.error_state() & HARDWARE_ERRORS
        if not bits & ~current:
            return False
        torque_limit = servo.get("TORQUE_LIMIT")
        servo.set_alarm(current | bits)
        if servo.get("TORQUE_LIMIT") != torque_limit and servo.shaft is not None:
            servo.shaft.on_write(servo, _TORQUE_LIMIT.address, _TORQUE_LIMIT.size, now)
        return True


def _refreshed(servo: EmulatedServo, frame: Frame, reply: Reply, now: float) -> Reply:
    """``reply`` as the servo would have sent it had the new alarm been up when it answered:
    a PING/READ is answered again (no side effects); otherwise the error byte gains the bits."""
    if frame.valid and frame.instruction in _SIDE_EFFECT_FREE:
        fresh = servo.handle(frame, now)
        if fresh is not None:
            return Reply(reply.delay_s, fresh, reply.servo_id)
    data = bytearray(reply.data)
    data[4] |= servo.error_state()
    data[-1] = checksum(data[2:-1])
    return Reply(reply.delay_s, bytes(data), reply.servo_id)


@overload
def install_faults(
    chain: ServoChain, spec: FaultSpec, *, seed: int = 0, t0: float = 0.0
) -> ChainFaults: ...


@overload
def install_faults(
    chain: Protocol2Chain, spec: FaultSpec, *, seed: int = 0, t0: float = 0.0
) -> Protocol2Faults: ...


def install_faults(
    chain: ServoChain | Protocol2Chain, spec: FaultSpec, *, seed: int = 0, t0: float = 0.0
) -> ChainFaults | Protocol2Faults:
    """Make ``chain`` apply ``spec`` (``at_s`` counted from clock time ``t0``): a Protocol 1.0
    chain through :class:`ChainFaults`, a Protocol 2.0 one through
    :class:`~hexa.emulator.faults2.Protocol2Faults`.

    Raises :class:`~hexa.errors.ConfigError` (field ``faults.<kind>[i].id``) when a timed
    fault names a servo that is not on the chain.
    """
    spec.check_ids(chain.ids)
    injector = FaultInjector(spec, seed=seed, t0=t0)
    if isinstance(chain, ServoChain):
        faults: ChainFaults | Protocol2Faults = ChainFaults(chain, injector)
    else:
        faults = Protocol2Faults(chain, injector)
    chain.faults = faults
    return faults


def cli_faults(
    chain: ServoChain | Protocol2Chain, text: str, seed: int = 0
) -> ChainFaults | Protocol2Faults:
    """Install the ``--faults`` form ``text`` on ``chain``, ``at_s`` counted from now
    (monotonic clock, as the pty emulator's); every error is a ConfigError naming ``--faults``."""
    try:
        return install_faults(chain, FaultSpec.parse(text), seed=seed, t0=time.monotonic())
    except ConfigError as exc:
        if exc.field == "--faults":
            raise
        raise ConfigError(str(exc), field="--faults") from None
