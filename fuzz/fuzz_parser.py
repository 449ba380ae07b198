"""Fuzz harness for hexa's two Protocol 1.0 parsers: the master's PacketParser and the emulated
servo's InstructionParser.

One input is split into a control part (the first 4 bytes seed the chunking and the arrival
times) and a byte stream. Both parsers are fed the stream in those chunks and must:

- never raise;
- keep their buffer bounded after every feed (PacketParser: < MAX_PARAMS + 6 = 256 bytes;
  InstructionParser: < 255 + 4 = 259 bytes, the longest frame a length byte can announce);
- account for every byte: fed = discarded + bytes of the packets returned + still buffered;
- return only packets that occur verbatim in the stream (valid ones re-encode to the same bytes).

Run with atheris (coverage-guided, for long runs; see fuzz/README.md)::

    python fuzz/fuzz_parser.py fuzz/corpus -max_total_time=3600

or without atheris, over the corpus plus N random inputs (what the test suite does)::

    python fuzz/fuzz_parser.py --smoke 10000 fuzz/corpus
"""

from __future__ import annotations

import random
import sys
from collections.abc import Iterable, Iterator
from pathlib import Path

from hexa.emulator.framing import INTER_BYTE_TIMEOUT_S, InstructionParser
from hexa.protocol.packet import HEADER, MAX_PARAMS, OVERHEAD, PacketParser, checksum

PACKET_BUFFER_BOUND = MAX_PARAMS + OVERHEAD
FRAME_BUFFER_BOUND = 0xFF + 4
CONTROL_BYTES = 4


def chunks(data: bytes) -> tuple[bytes, list[tuple[bytes, float]]]:
    """The stream of ``data`` and its chunks with arrival times (deterministic in ``data``)."""
    control, stream = data[:CONTROL_BYTES], data[CONTROL_BYTES:]
    rng = random.Random(int.from_bytes(control, "little"))
    longest = 1 + (control[0] % 64 if control else 0)
    out: list[tuple[bytes, float]] = []
    now, pos = 0.0, 0
    while pos < len(stream):
        size = rng.randint(1, longest)
        now += rng.choice((0.0, 1e-5, 1e-3, INTER_BYTE_TIMEOUT_S * 1.5))
        out.append((stream[pos : pos + size], now))
        pos += size
    return stream, out


def _frame_bytes(servo_id: int, code: int, params: bytes, check: int | None = None) -> bytes:
    body = bytes((servo_id, len(params) + 2, code)) + params
    return HEADER + body + bytes((checksum(body) if check is None else check,))


def check_packet_parser(stream: bytes, pieces: Iterable[tuple[bytes, float]]) -> None:
    parser = PacketParser()
    fed = consumed = 0
    for piece, _ in pieces:
        fed += len(piece)
        for packet in parser.feed(piece):
            frame = _frame_bytes(packet.servo_id, packet.code, packet.params)
            assert frame in stream, f"PacketParser invented {frame.hex()}"
            consumed += len(frame)
        assert len(parser) < PACKET_BUFFER_BOUND, f"PacketParser holds {len(parser)} bytes"
    assert fed == parser.discarded + consumed + len(parser), "PacketParser lost count of bytes"


def check_instruction_parser(stream: bytes, pieces: Iterable[tuple[bytes, float]]) -> None:
    parser = InstructionParser()
    fed = consumed = 0
    for piece, now in pieces:
        fed += len(piece)
        for frame in parser.feed(piece, now):
            raw = _frame_bytes(frame.servo_id, frame.instruction, frame.params)
            if frame.valid:
                assert raw in stream, f"InstructionParser invented {raw.hex()}"
            else:
                assert raw[:-1] in stream, f"InstructionParser invented {raw[:-1].hex()}"
            consumed += len(raw)
        assert len(parser) < FRAME_BUFFER_BOUND, f"InstructionParser holds {len(parser)} bytes"
    assert fed == parser.discarded + consumed + len(parser), "InstructionParser lost bytes"


def test_one_input(data: bytes) -> None:
    """The fuzz target: one input through both parsers (AssertionError = a finding)."""
    stream, pieces = chunks(data)
    check_packet_parser(stream, pieces)
    check_instruction_parser(stream, pieces)


def corpus(paths: Iterable[str | Path]) -> Iterator[bytes]:
    """Every file under ``paths`` (files or directories), as inputs."""
    for path in map(Path, paths):
        files = sorted(p for p in path.rglob("*") if p.is_file()) if path.is_dir() else [path]
        for file in files:
            yield file.read_bytes()


def random_inputs(n: int, seed: int = 0) -> Iterator[bytes]:
    """``n`` inputs mixing noise, 0xFF runs and well-formed packets."""
    rng = random.Random(seed)
    for _ in range(n):
        parts = [rng.randbytes(CONTROL_BYTES)]
        for _ in range(rng.randint(0, 12)):
            kind = rng.random()
            if kind < 0.3:
                parts.append(rng.randbytes(rng.randint(0, 40)))
            elif kind < 0.45:
                parts.append(b"\xff" * rng.randint(1, 5))
            else:
                params = rng.randbytes(rng.choice((0, 1, 2, 6, rng.randint(0, 253))))
                check = None if rng.random() < 0.7 else rng.randrange(256)
                frame = _frame_bytes(rng.randrange(256), rng.randrange(256), params, check)
                parts.append(frame[: rng.randint(1, len(frame))] if rng.random() < 0.2 else frame)
        yield b"".join(parts)


def smoke(n: int, paths: Iterable[str | Path]) -> int:
    """Run the target over ``paths`` and ``n`` random inputs; the number of inputs run."""
    count = 0
    for data in (*corpus(paths), *random_inputs(n)):
        test_one_input(data)
        count += 1
    return count


def main(argv: list[str]) -> int:
    if len(argv) > 1 and argv[1] == "--smoke":
        n = int(argv[2]) if len(argv) > 2 and argv[2].isdigit() else 1000
        paths = argv[3:] if len(argv) > 2 and argv[2].isdigit() else argv[2:]
        print(f"fuzz_parser: {smoke(n, paths)} inputs, no finding")
        return 0
    try:
        import atheris
    except ImportError:
        print("fuzz_parser: atheris is not installed (pip install atheris); "
              "use --smoke N for a run without it", file=sys.stderr)
        return 2
    atheris.instrument_all()
    atheris.Setup(argv, test_one_input)
    atheris.Fuzz()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
