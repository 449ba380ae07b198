"""``hexa emulate``: serve emulated servos on a pty until SIGINT or SIGTERM.

Any master (hexa's serial transport, DynamixelSDK, a terminal program) opens ``--link`` as
if it were a USB2Dynamixel and talks to the emulated chain: AX-12A servos on Protocol 1.0 by
default, or the servos of ``--model`` (``xl430-w250`` …) on Protocol 2.0.
"""

from __future__ import annotations

import argparse
import signal
import threading
from types import FrameType
from typing import Any

from hexa.cli.common import (
    add_baud_argument,
    add_ids_argument,
    add_live_arguments,
    ax_baud_rate,
    baud_rate,
    id_list,
    id_ranges,
    live_options,
)
from hexa.emulator.chain import ServoChain
from hexa.emulator.chain2 import Protocol2Chain
from hexa.emulator.faults import cli_faults
from hexa.emulator.line import BAUD_TOLERANCE, Line
from hexa.emulator.pty import PtyEmulator
from hexa.errors import ConfigError
from hexa.servo.model import ServoModel
from hexa.servo.registry import servo_model

LIVE_FRAME_RATE_HZ = 30.0
"""Frames a second of ``--live`` (with ``--world``)."""


def register(subparsers: Any) -> None:
    parser: argparse.ArgumentParser = subparsers.add_parser(
        "emulate", help="serve emulated servos (AX-12A, or --model) on a pseudo-terminal",
        description=__doc__.splitlines()[0] if __doc__ else None,
    )
    parser.add_argument("--link", required=True, metavar="PATH",
                        help="symlink to create, pointing at the pty slave")
    parser.add_argument("--model", metavar="NAME",
                        help="servo model on the chain (hexa plugins: servo_model), e.g. "
                             "xl430-w250 for X-series servos on Protocol 2.0 "
                             "(default: ax-12a on Protocol 1.0)")
    add_ids_argument(parser, "1-18", "servo ids on the chain")
    add_baud_argument(parser)
    parser.add_argument("--no-wire-timing", action="store_true",
                        help="answer at once instead of after return delay and byte times")
    parser.add_argument("--motion", choices=("dynamic", "kinematic"), default="dynamic",
                        help="how shafts move without --world: the AX-12A compliance "
                             "controller and motor model shared with the twin (default), or "
                             "straight toward the goal at the servo's top speed")
    parser.add_argument("--world", metavar="CONFIG",
                        help="serve the MuJoCo twin of a run config (its robot and "
                             "backend.sim sections; ids come from the robot) in real time")
    parser.add_argument("--faults", metavar="SPEC",
                        help='inject faults, e.g. "corrupt=0.02,drop=0.01,silence=5@3.0" '
                             "(ID@SECONDS from start, ID@SECONDS+FOR for FOR seconds; "
                             "docs/reliability.md)")
    parser.add_argument("--seed", type=int, default=0, help="seed of --faults (default 0)")
    add_live_arguments(parser)
    parser.set_defaults(func=run)


def chosen_model(args: argparse.Namespace) -> ServoModel | None:
    """The ``--model`` named, ``None`` for the AX-12A chain; ConfigError naming ``--model``."""
    name = getattr(args, "model", None)
    if name is None:
        return None
    try:
        model = servo_model(name)
    except ValueError as exc:
        raise ConfigError(str(exc), field="--model") from None
    if model.name == "ax-12a":
        return None
    if not model.speaks(2):
        raise ConfigError(
            f"{model.title} speaks Protocol 1.0 only; the emulator serves the AX-12A on 1.0 "
            "and Protocol 2.0 models (xl430-w250, xm430-w350, xl330-m288, mx-28-2, ...)",
            field="--model")
    return model


def build_protocol2_chain(args: argparse.Namespace, model: ServoModel) -> Protocol2Chain:
    """Servos of ``model`` on Protocol 2.0 at ``--baud`` (one of the model's rates)."""
    ids, baud = id_list(args.ids), baud_rate(args.baud)
    if not any(abs(b - baud) <= BAUD_TOLERANCE * baud for b in model.baud_rates.values()):
        rates = ", ".join(str(b) for b in sorted(model.baud_rates.values()))
        raise ConfigError(f"{baud} is not a {model.title} rate ({rates})", field="--baud")
    if getattr(args, "world", None):
        raise ConfigError("--world serves the robot of its config; drop --model",
                          field="--model")
    chain = Protocol2Chain.of_model(model, [i for i in ids if i <= 252], baud)
    if getattr(args, "faults", None) is not None:
        cli_faults(chain, args.faults, args.seed)
    return chain


def build_chain(args: argparse.Namespace) -> ServoChain:
    """The servo chain the options describe (the seam for ``--world`` and ``--faults``)."""
    ids, baud = id_list(args.ids), ax_baud_rate(args.baud)
    if getattr(args, "motion", "dynamic") == "kinematic":
        return ServoChain.kinematic(ids, baud)
    from hexa.emulator.dynamics import dynamic_chain

    return dynamic_chain(ids, baud)


def run(args: argparse.Namespace) -> int:
    live = live_options(args)
    if live is not None and not getattr(args, "world", None):
        raise ConfigError("needs --world (a live view shows the twin)", field="--live")
    twin = None
    model = chosen_model(args)
    chain: Line
    if model is not None:
        chain = build_protocol2_chain(args, model)
        title = model.title
    else:
        if getattr(args, "world", None):
            from hexa.sim.realtime import RealtimeTwin

            twin = RealtimeTwin.from_config(args.world, ax_baud_rate(args.baud))
        ax_chain = twin.chain if twin is not None else build_chain(args)
        if getattr(args, "faults", None) is not None:
            cli_faults(ax_chain, args.faults, args.seed)
        title = ax_chain.servos[0].table.name if isinstance(ax_chain, ServoChain) else (
            twin.twin.world.servo_model.title if twin is not None else "AX-12A")
        chain = ax_chain
    stop = threading.Event()

    def on_signal(signum: int, frame: FrameType | None) -> None:
        stop.set()

    previous = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        with PtyEmulator(chain, args.link, wire_timing=not args.no_wire_timing) as emulator:
            if twin is not None:
                twin.start(emulator.lock)
            timing = "no wire timing" if args.no_wire_timing else "wire timing"
            print(
                f"hexa emulate: {len(chain.ids)} {title} (ids {id_ranges(chain.ids)}) on "
                f"{args.link} -> {emulator.device} at {chain.baudrate} baud, {timing}",
                flush=True,
            )
            feed = None
            if live is not None and twin is not None:
                from hexa.live import LiveView, TwinFeed

                feed = TwinFeed(LiveView(**live, robot=twin.twin.world.robot),  # type: ignore[arg-type]
                                twin.twin.world)
            period = 1.0 / LIVE_FRAME_RATE_HZ if feed is not None else 1.0
            try:
                while not stop.wait(period):
                    if feed is not None:
                        with emulator.lock:
                            feed.publish()
            finally:
                if feed is not None:
                    feed.view.close()
    finally:
        if twin is not None:
            twin.stop()
        for signum, handler in previous.items():
            signal.signal(signum, handler)
    return 0
