"""Protocol 1.0 codec and the incremental parser (worked examples, then hypothesis)."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hexa.protocol.instructions import Instruction
from hexa.protocol.packet import (
    BROADCAST_ID,
    HEADER,
    MAX_PARAMS,
    OVERHEAD,
    Packet,
    PacketParser,
    checksum,
    encode_instruction,
    encode_status,
    packet_length,
)

MAX_PACKET = MAX_PARAMS + OVERHEAD

# -- the reference's worked examples -------------------------------------------------------


def test_ping_and_its_status() -> None:
    assert encode_instruction(1, Instruction.PING) == bytes.fromhex("FFFF010201FB")
    assert encode_status(1, 0) == bytes.fromhex("FFFF010200FC")


def test_read_and_its_status() -> None:
    request = encode_instruction(1, Instruction.READ, bytes((0x2B, 0x01)))
    assert request == bytes.fromhex("FFFF0104022B01CC")
    assert encode_status(1, 0, b"\x20") == bytes.fromhex("FFFF01030020DB")


def test_sync_write_goal_and_speed_to_two_servos() -> None:
    params = bytes.fromhex("1E04" "0010005001" "0120026003")
    packet = encode_instruction(BROADCAST_ID, Instruction.SYNC_WRITE, params)
    assert packet == bytes.fromhex("FFFFFE0E831E0400100050010120026003" "67")


def test_action_broadcast() -> None:
    assert encode_instruction(BROADCAST_ID, Instruction.ACTION) == bytes.fromhex("FFFFFE0205FA")


def test_checksum_and_length() -> None:
    assert checksum(bytes((1, 2, 1))) == 0xFB
    assert packet_length(2) == 8


def test_status_error_flags_are_named() -> None:
    (status,) = PacketParser().feed(encode_status(3, 0x24))
    assert status.error == 0x24
    assert status.error_flags == ["OVERHEATING", "OVERLOAD"]


@pytest.mark.parametrize(("servo_id", "params"), [(0xFF, b""), (-1, b""), (1, bytes(251))])
def test_encode_rejects_bad_id_or_too_many_params(servo_id: int, params: bytes) -> None:
    with pytest.raises(ValueError):
        encode_instruction(servo_id, Instruction.WRITE, params)


# -- hypothesis ------------------------------------------------------------------------------

ids = st.integers(0, 0xFD)
packets = st.builds(
    Packet, ids, st.integers(0, 0xFF), st.binary(max_size=MAX_PARAMS)
)


def _wire(pkts: list[Packet]) -> bytes:
    return b"".join(encode_status(p.servo_id, p.code, p.params) for p in pkts)


def _valid_at(wire: bytes, pos: int) -> bool:
    """Whether a complete, checksum-valid packet starts at ``pos`` of ``wire``."""
    if len(wire) < pos + 4 or wire[pos + 2] == 0xFF:
        return False
    length = wire[pos + 3]
    total = length + 4
    if length < 2 or length > MAX_PARAMS + 2 or len(wire) < pos + total:
        return False
    return checksum(wire[pos + 2 : pos + total - 1]) == wire[pos + total - 1]


def _ambiguous(pkts: list[Packet]) -> bool:
    """Whether a packet of the stream holds, from its third byte on, the start of another
    complete, valid packet of the wire. Protocol 1.0 has no escaping: such a stream reads
    as well as a truncated packet followed by that one, and the parser takes the inner packet
    (its recovery from truncation, tested below), so no parser can return these as sent."""
    wire, start = _wire(pkts), 0
    for pkt in pkts:
        end = start + packet_length(len(pkt.params))
        if any(wire[pos : pos + 2] == HEADER and _valid_at(wire, pos)
               for pos in range(start + 2, end)):
            return True
        start = end
    return False


streams = st.lists(packets, min_size=1, max_size=6).filter(lambda pkts: not _ambiguous(pkts))


@given(packets)
def test_round_trip(pkt: Packet) -> None:
    parser = PacketParser()
    assert parser.feed(encode_status(pkt.servo_id, pkt.code, pkt.params)) == [pkt]
    assert len(parser) == 0 and parser.corrupt == 0


@given(streams, st.data())
def test_every_split_point_of_a_valid_stream(pkts: list[Packet], data: st.DataObject) -> None:
    wire = _wire(pkts)
    cut = data.draw(st.integers(0, len(wire)))
    parser = PacketParser()
    assert parser.feed(wire[:cut]) + parser.feed(wire[cut:]) == pkts
    assert parser.corrupt == 0


@settings(max_examples=30)
@given(streams)
def test_byte_by_byte(pkts: list[Packet]) -> None:
    parser = PacketParser()
    out: list[Packet] = []
    for i in range(len(_wire(pkts))):
        out += parser.feed(_wire(pkts)[i : i + 1])
    assert out == pkts


@given(st.lists(st.binary(max_size=600), max_size=8))
def test_random_garbage_never_raises_and_the_buffer_stays_bounded(chunks: list[bytes]) -> None:
    parser = PacketParser()
    for chunk in chunks:
        parser.feed(chunk)
        assert len(parser) < MAX_PACKET


@given(st.binary(max_size=300), packets)
def test_garbage_then_a_good_packet(garbage: bytes, pkt: Packet) -> None:
    """Garbage without a header in it cannot hide the packet behind it."""
    garbage = garbage.replace(b"\xff", b"\x00")
    parser = PacketParser()
    assert parser.feed(garbage + encode_status(pkt.servo_id, pkt.code, pkt.params)) == [pkt]


@given(packets, st.integers(0, 255), packets)
def test_corrupted_checksum_is_dropped_and_the_next_packet_kept(
    bad: Packet, flip: int, good: Packet
) -> None:
    wire = bytearray(encode_status(bad.servo_id, bad.code, bad.params))
    wire[-1] ^= flip or 1
    parser = PacketParser()
    out = parser.feed(bytes(wire) + encode_status(good.servo_id, good.code, good.params))
    assert out[-1:] == [good]
    assert bad not in out or bad == good
    assert parser.corrupt >= 1


@given(packets, st.data(), packets)
def test_truncated_packet_then_a_good_one(first: Packet, data: st.DataObject, good: Packet) -> None:
    wire = encode_status(first.servo_id, first.code, first.params)
    cut = data.draw(st.integers(1, len(wire) - 1))
    parser = PacketParser()
    good_wire = encode_status(good.servo_id, good.code, good.params)
    out = parser.feed(wire[:cut]) + parser.feed(good_wire)
    assert out == [good]


@given(st.integers(1, 5), packets)
def test_extra_ff_before_the_header(extra: int, pkt: Packet) -> None:
    parser = PacketParser()
    out = parser.feed(b"\xff" * extra + encode_status(pkt.servo_id, pkt.code, pkt.params))
    assert out == [pkt]


def test_header_split_across_feeds_keeps_the_trailing_ff() -> None:
    parser = PacketParser()
    wire = encode_status(1, 0)
    assert parser.feed(b"\x00\x00" + wire[:1]) == []
    assert parser.feed(wire[1:]) == [Packet(1, 0, b"")]


def test_bad_length_is_counted_corrupt() -> None:
    parser = PacketParser()
    assert parser.feed(b"\xff\xff\x01\x01" + encode_status(2, 0)) == [Packet(2, 0, b"")]
    assert parser.corrupt == 1


# -- encoding, against the packet built by parts

@settings(max_examples=200, deadline=None)
@given(st.integers(0, 0xFE), st.integers(0, 0xFF), st.binary(max_size=250))
def test_a_frame_is_header_body_and_the_checksum_of_the_body(
    servo_id: int, code: int, params: bytes
) -> None:
    body = bytes((servo_id, len(params) + 2, code)) + params
    expected = HEADER + body + bytes((checksum(body),))
    assert encode_instruction(servo_id, code, params) == expected
    assert encode_status(servo_id, code, bytearray(params)) == expected
    assert encode_instruction(servo_id, code, list(params)) == expected  # type: ignore[arg-type]
    assert PacketParser().feed(expected)[0].params == params
