"""``hexa servo``: bring up and recover one servo (info, set-id, set-baud, reboot).

``info`` prints its control table by name; ``set-id``, ``set-baud`` and ``reboot`` change it.

Every subcommand finds the servo first (``--protocol auto`` tries Protocol 1.0, then 2.0, at
``--baud``), reads its model number and takes the model's control table from the servo models
(``hexa plugins``: servo_model). Bad input — an id or rate out of range, a new id that is taken,
a rate the model cannot run at, REBOOT on Protocol 1.0 — is one line and exit code 2, checked
before anything is written; a servo that does not answer is one line and exit code 1.
"""

from __future__ import annotations

import argparse
import asyncio
import json
from collections.abc import Callable, Coroutine
from dataclasses import dataclass
from typing import Any

from hexa.bus import Bus, RetryPolicy, Timing
from hexa.cli.common import (
    add_baud_argument,
    add_transport_argument,
    baud_rate,
    bounded_number,
    check_transport,
)
from hexa.cli.scan import (
    add_protocol_argument,
    add_timeout_argument,
    open_transport,
    protocols,
    timeout_s,
)
from hexa.errors import BusTimeout, ConfigError, HexaError, ProtocolError
from hexa.protocol.codec import BUILTIN, UnsupportedInstruction
from hexa.servo.model import ServoModel
from hexa.servo.registry import models_by_number

RETRY = RetryPolicy(max_attempts=3)
SETTLE_S = 0.05
"""Wait after a write that restarts the servo's UART (a new id, a new rate, a reboot)."""


class ServoMissing(HexaError):
    """No servo answers at the id, protocol and rate given (exit code 1)."""


def register(subparsers: Any) -> None:
    parser: argparse.ArgumentParser = subparsers.add_parser(
        "servo", help="inspect or change one servo: info, set-id, set-baud, reboot",
        description=__doc__.splitlines()[0] if __doc__ else None,
    )
    commands = parser.add_subparsers(dest="servo_command", metavar="COMMAND", required=True)

    def command(name: str, help: str) -> argparse.ArgumentParser:
        sub: argparse.ArgumentParser = commands.add_parser(name, help=help, description=help)
        sub.add_argument("--port", required=True, metavar="PORT",
                         help="serial device, pyserial URL or transport spec")
        sub.add_argument("--id", required=True, metavar="N", help="the servo's id")
        add_protocol_argument(sub)
        add_timeout_argument(sub)
        add_transport_argument(sub)
        return sub

    info = command("info", "print the servo's control table by register name")
    add_baud_argument(info)
    info.add_argument("--json", action="store_true", help="print one JSON object")
    info.set_defaults(func=run, action=_info)
    set_id = command("set-id", "give the servo a new id (refused if the id is taken)")
    add_baud_argument(set_id)
    set_id.add_argument("--new-id", required=True, metavar="M", help="the id to give it")
    set_id.set_defaults(func=run, action=_set_id)
    set_baud = command("set-baud", "set the servo's baud rate (it answers there afterwards)")
    add_baud_argument(set_baud, help="the new rate in bit/s (one of the model's)")
    set_baud.add_argument("--current-baud", default="1000000", metavar="BPS",
                          help="the rate the servo runs at now (default 1000000)")
    set_baud.set_defaults(func=run, action=_set_baud)
    reboot = command("reboot", "restart the servo (Protocol 2.0; clears a latched hardware "
                     "error)")
    add_baud_argument(reboot)
    reboot.set_defaults(func=run, action=_reboot)


@dataclass(slots=True)
class Target:
    """The servo found: on which bus, which model."""

    bus: Bus
    servo_id: int
    model: ServoModel
    model_number: int
    timeout: float | None
    """``--timeout-ms`` (``None``: the computed reply timeout)."""

    @property
    def protocol(self) -> int:
        return int(self.bus.codec.version)


def _id(text: str, option: str, high: int = 253) -> int:
    return int(bounded_number(text, option, 0, high, what="a servo id", whole=True))


async def _open(port: str, baud: int, protocol: int, timeout: float | None,
                transport: str | None = None) -> Bus:
    """A bus on ``port`` (through ``--transport``'s transport when given); ``timeout``
    (``--timeout-ms``) is every reply's margin."""
    timing = Timing(margin_s=timeout) if timeout is not None else None
    bus = Bus(open_transport(port, baud, transport), retry=RETRY,
              codec=BUILTIN[str(protocol)], timing=timing)
    await bus.start()
    return bus


async def _ping(bus: Bus, servo_id: int, timeout: float | None) -> int | None:
    """The model number of ``servo_id`` on ``bus``, or ``None`` when it does not answer
    within ``timeout`` (``None``: the computed one)."""
    codec = bus.codec
    if servo_id > codec.max_id:
        return None
    try:
        status = await bus.transact(codec.ping(servo_id), servo_id, codec.ping_params,
                                    timeout=timeout)
        assert status is not None
        if codec.ping_params >= 2 and len(status.params) >= 2:
            return int.from_bytes(status.params[:2], "little")
        reply = await bus.transact(codec.read(servo_id, 0, 2), servo_id, 2, timeout=timeout)
        assert reply is not None
        return int.from_bytes(reply.params, "little")
    except (BusTimeout, ProtocolError):
        return None


async def _find(args: argparse.Namespace, baud: int) -> Target:
    """The servo of ``--id`` on the first protocol it answers on; :class:`ServoMissing`."""
    servo_id = _id(args.id, "--id")
    tried = protocols(args.protocol)
    timeout = timeout_s(args)
    for protocol in tried:
        bus = await _open(args.port, baud, protocol, timeout, args.transport)
        number = await _ping(bus, servo_id, timeout)
        if number is not None:
            models = [m for m in models_by_number(number) if m.speaks(protocol)]
            if not models:
                await bus.aclose()
                raise ServoMissing(f"servo {servo_id} on {args.port} reports model number "
                                   f"{number}, which no servo model knows (hexa plugins)")
            return Target(bus, servo_id, models[0], number, timeout)
        await bus.aclose()
    names = " or ".join(f"{p}.0" for p in tried)
    raise ServoMissing(f"servo {servo_id} does not answer on {args.port} at {baud} bit/s "
                       f"(Protocol {names})")


def _decode(reg: Any, data: bytes) -> int:
    raw = int.from_bytes(data, "little")
    decode = getattr(reg, "decode", None)
    return int(decode(raw)) if decode is not None else raw


async def _info(args: argparse.Namespace) -> int:
    target = await _find(args, baud_rate(args.baud))
    bus, model = target.bus, target.model
    try:
        table = model.table
        size = table.size
        data = b""
        while len(data) < size:  # Protocol 1.0 READs carry at most 250 bytes
            count = min(size - len(data), 128)
            reply = await bus.transact(bus.codec.read(target.servo_id, len(data), count),
                                       target.servo_id, count)
            assert reply is not None
            data += reply.params
    finally:
        await bus.aclose()
    registers = [(reg, _decode(reg, data[reg.address : reg.address + reg.size]))
                 for reg in table]
    if args.json:
        print(json.dumps({
            "id": target.servo_id, "model": model.name, "model_number": target.model_number,
            "protocol": target.protocol, "baud": bus.baudrate,
            "registers": {reg.name: value for reg, value in registers},
        }))
        return 0
    print(f"servo {target.servo_id}: {model.title} (model number {target.model_number}), "
          f"Protocol {target.protocol}.0 at {bus.baudrate} bit/s")
    print(f"{'address':>7}  {'register':<24} {'value':>11}  {'area':<6} unit")
    for reg, value in registers:
        area = "EEPROM" if reg.eeprom else "RAM"
        print(f"{reg.address:>7}  {reg.name:<24} {value:>11}  {area:<6} {reg.unit}")
    return 0


async def _write_register(target: Target, name: str, value: int) -> None:
    """Write ``name`` (checked against the model's table first: ConfigError)."""
    reg = target.model.table[name]
    try:
        reg.check(value)
    except ValueError as exc:
        raise ConfigError(str(exc)) from None
    status = await target.bus.write_bytes(target.servo_id, reg.address,
                                          value.to_bytes(reg.size, "little"))
    if status is not None and status.error:
        flags = ", ".join(target.bus.codec.error_flags(status.error))
        hint = " (EEPROM is locked while torque is on: torque off first)" if (
            target.protocol == 2 and reg.eeprom) else ""
        raise ServoMissing(f"servo {target.servo_id} refused {name} = {value}: {flags}{hint}")


async def _set_id(args: argparse.Namespace) -> int:
    new_id = _id(args.new_id, "--new-id")
    target = await _find(args, baud_rate(args.baud))
    bus = target.bus
    try:
        if new_id > bus.codec.max_id:
            raise ConfigError(f"{new_id}: Protocol {target.protocol}.0 ids lie in "
                              f"0..{bus.codec.max_id}", field="--new-id")
        if new_id == target.servo_id:
            print(f"servo {target.servo_id} already has id {new_id}: nothing written")
            return 0
        taken = await _ping(bus, new_id, target.timeout)
        if taken is not None:
            raise ConfigError(f"id {new_id} is taken on {args.port} (a servo with model "
                              f"number {taken} answers there); nothing written",
                              field="--new-id")
        await _write_register(target, "ID", new_id)
        await asyncio.sleep(SETTLE_S)
        if await _ping(bus, new_id, target.timeout) is None:
            raise ServoMissing(f"servo {target.servo_id} took id {new_id} but does not "
                               "answer there")
    finally:
        await bus.aclose()
    print(f"servo {target.servo_id} is now servo {new_id} ({target.model.title}) on {args.port}")
    return 0


async def _set_baud(args: argparse.Namespace) -> int:
    new_baud = baud_rate(args.baud)
    current = baud_rate(args.current_baud, "--current-baud")
    target = await _find(args, current)
    bus, model = target.bus, target.model
    try:
        try:
            code = model.baud_code(new_baud)
        except ValueError as exc:
            raise ConfigError(str(exc), field="--baud") from None
        await _write_register(target, "BAUD_RATE", code)
    finally:
        await bus.aclose()
    await asyncio.sleep(SETTLE_S)
    rate = model.baud_rate(code)
    check = await _open(args.port, rate, target.protocol, target.timeout, args.transport)
    try:
        if await _ping(check, target.servo_id, target.timeout) is None:
            raise ServoMissing(f"servo {target.servo_id} took Baud Rate {code} but does not "
                               f"answer at {rate} bit/s")
    finally:
        await check.aclose()
    print(f"servo {target.servo_id} ({model.title}) now runs at {rate} bit/s "
          f"(Baud Rate {code})")
    return 0


async def _reboot(args: argparse.Namespace) -> int:
    target = await _find(args, baud_rate(args.baud))
    bus = target.bus
    try:
        try:
            await bus.reboot(target.servo_id)
        except UnsupportedInstruction as exc:
            raise ConfigError(f"{exc}: the AX/MX alarm clears when the load goes",
                              field="--protocol") from None
        await asyncio.sleep(SETTLE_S)
        if await _ping(bus, target.servo_id, target.timeout) is None:
            raise ServoMissing(f"servo {target.servo_id} did not come back after REBOOT")
    finally:
        await bus.aclose()
    print(f"servo {target.servo_id} ({target.model.title}) rebooted")
    return 0


def run(args: argparse.Namespace) -> int:
    """Run the subcommand; :class:`ServoMissing` reaches ``hexa``'s error line (exit 1)."""
    if args.transport is not None:
        check_transport(args.transport)  # ConfigError naming --transport (exit 2)
    action: Callable[[argparse.Namespace], Coroutine[Any, Any, int]] = args.action
    return asyncio.run(action(args))
