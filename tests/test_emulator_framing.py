"""Instruction framing with servo semantics."""

from __future__ import annotations

from hexa.emulator import Frame, InstructionParser
from hexa.protocol.packet import encode_instruction

PING_1 = encode_instruction(1, 0x01)


def test_frames_survive_any_chunking() -> None:
    stream = PING_1 + encode_instruction(2, 0x02, bytes([0, 3]))
    parser = InstructionParser()
    frames = [f for b in stream for f in parser.feed(bytes([b]))]
    assert frames == [Frame(1, 0x01, b""), Frame(2, 0x02, bytes([0, 3]))]
    assert len(parser) == 0


def test_bad_checksum_frame_keeps_its_id_and_the_next_frame_parses() -> None:
    bad = bytearray(encode_instruction(4, 0x03, bytes([25, 1])))
    bad[-1] ^= 0x01
    parser = InstructionParser()
    frames = parser.feed(bytes(bad) + PING_1)
    assert frames == [Frame(4, 0x03, bytes([25, 1]), valid=False), Frame(1, 0x01, b"")]
    assert parser.bad_checksums == 1


def test_noise_before_a_header_is_skipped() -> None:
    parser = InstructionParser()
    assert parser.feed(b"\x00\x13\xff" + PING_1) == [Frame(1, 0x01, b"")]
    assert parser.discarded == 3


def test_triple_ff_header() -> None:
    assert InstructionParser().feed(b"\xff" + PING_1) == [Frame(1, 0x01, b"")]


def test_gap_over_100ms_drops_the_partial_packet() -> None:
    parser = InstructionParser()
    assert parser.feed(PING_1[:3], now=0.0) == []
    assert parser.feed(PING_1[3:], now=0.2) == []
    assert parser.feed(PING_1, now=0.25) == [Frame(1, 0x01, b"")]


def test_short_gap_keeps_the_partial_packet() -> None:
    parser = InstructionParser()
    parser.feed(PING_1[:3], now=0.0)
    assert parser.feed(PING_1[3:], now=0.05) == [Frame(1, 0x01, b"")]


def test_impossible_length_is_dropped() -> None:
    parser = InstructionParser()
    assert parser.feed(b"\xff\xff\x01\x01" + PING_1) == [Frame(1, 0x01, b"")]
