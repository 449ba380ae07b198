"""The protocol codecs: Protocol 2.0 framing (CRC-16, stuffing, fast replies) checked against
DynamixelSDK's own functions and the e-Manual's examples, Protocol 1.0 against its framing, and
the ``protocol`` plugin role."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hexa.plugins import PluginManager
from hexa.protocol import packet2 as p2
from hexa.protocol.codec import PROTOCOL1, PROTOCOL2, UnsupportedInstruction
from hexa.protocol.crc import crc16
from hexa.protocol.errors import decode_error2
from hexa.protocol.packet import Packet, encode_instruction, encode_status

sdk = pytest.importorskip("dynamixel_sdk")
HANDLER = sdk.PacketHandler(2.0)


def sdk_tx(servo_id: int, instruction: int, params: bytes) -> bytes:
    """The packet DynamixelSDK's txPacket puts on the wire (stuffing, header, CRC)."""
    length = len(params) + 3
    packet = [0, 0, 0, 0, servo_id, length & 0xFF, length >> 8, instruction, *params, 0, 0]
    packet = HANDLER.addStuffing(packet)
    total = (packet[5] | packet[6] << 8) + 7
    packet[0:4] = [0xFF, 0xFF, 0xFD, 0x00]
    crc = HANDLER.updateCRC(0, packet, total - 2)
    packet[total - 2 : total] = [crc & 0xFF, crc >> 8]
    return bytes(packet[:total])


def test_crc16_check_value_and_the_emanual_ping() -> None:
    assert crc16(b"123456789") == 0xFEE8
    assert p2.encode_instruction(1, 0x01) == bytes.fromhex("fffffd0001030001194e")


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=64))
def test_crc16_is_the_sdks(data: bytes) -> None:
    assert crc16(data) == HANDLER.updateCRC(0, list(data), len(data))


bodies = st.lists(st.sampled_from([0xFF, 0xFD, 0x00, 0x55, 0x12]), max_size=24).map(bytes)


@settings(max_examples=500, deadline=None)
@given(st.integers(0, 0xFC), st.sampled_from([0x02, 0x03, 0x83, 0x92]), bodies)
def test_instruction_packets_are_the_sdks(servo_id: int, instruction: int, params: bytes) -> None:
    assert p2.encode_instruction(servo_id, instruction, params) == sdk_tx(
        servo_id, instruction, params)


@settings(max_examples=500, deadline=None)
@given(bodies)
def test_unstuff_inverts_stuff_and_leaves_no_header_in_the_body(body: bytes) -> None:
    stuffed = p2.stuff(body)
    assert p2.unstuff(stuffed) == body
    assert b"\xff\xff\xfd\x00" not in stuffed


@settings(max_examples=300, deadline=None)
@given(st.integers(0, 0xFC), st.integers(0, 0xFF), bodies)
def test_status_packets_parse_back_in_any_split_and_the_sdk_reads_them(
    servo_id: int, error: int, params: bytes
) -> None:
    wire = p2.encode_status(servo_id, error, params)
    for cut in range(len(wire) + 1):
        parser = p2.Packet2Parser()
        assert parser.feed(wire[:cut]) + parser.feed(wire[cut:]) == [
            Packet(servo_id, error, params)]
    # un-stuffed as a byte-string replacement would (DynamixelSDK's removeStuffing looks back
    # at bytes it has already moved, and drops the FD of FD FF FD FD after FF FF FD FD)
    body = wire[7:-2].replace(b"\xff\xff\xfd\xfd", b"\xff\xff\xfd")
    assert body == bytes((0x55, error)) + params
    assert HANDLER.updateCRC(0, list(wire), len(wire) - 2) == wire[-2] | wire[-1] << 8


def test_a_fast_sync_read_reply_splits_into_its_blocks() -> None:
    blocks = [(0, 1, b"\x00\x08\x00\x00"), (0x80, 7, b"\xff\xff\xfd\x00"),
              (4, 3, b"\x01\x02\x03\x04")]
    wire = p2.encode_fast_reply(blocks)
    assert wire[4] == 0xFE and (wire[5] | wire[6] << 8) == 1 + 3 * (4 + 4)
    [status] = p2.Packet2Parser().feed(wire)
    assert len(status.params) == p2.fast_reply_params(3, 4)
    assert p2.split_fast_reply(status.code, status.params, [4, 4, 4]) == blocks
    # each block's CRC covers the packet up to it (the last one is the packet's)
    first_crc_at = 8 + 2 + 4
    assert crc16(wire[:first_crc_at]) == wire[first_crc_at] | wire[first_crc_at + 1] << 8
    assert p2.split_fast_reply(status.code, status.params, [4, 4]) is None


def test_a_body_stuffed_wrongly_is_corrupt() -> None:
    good = p2.encode_status(2, 0, b"\xff\xff\xfd\x07")
    assert b"\xff\xff\xfd\xfd\x07" in good
    body = b"\x55\x00\xff\xff\xfd\x07"  # no stuffing FD
    length = len(body) + 2
    head = p2.HEADER + bytes((2, length, 0)) + body
    crc = crc16(head)
    parser = p2.Packet2Parser()
    assert parser.feed(head + bytes((crc & 0xFF, crc >> 8)) + good) == [
        Packet(2, 0, b"\xff\xff\xfd\x07")]
    assert parser.corrupt >= 1


def test_the_parser_skips_noise_bad_crcs_instruction_echoes_and_truncations() -> None:
    good = p2.encode_status(5, 0, b"\x10\x20")
    bad = bytearray(good)
    bad[-1] ^= 1
    echo = p2.encode_instruction(5, 0x02, b"\x84\x00\x04\x00")
    parser = p2.Packet2Parser()
    out = parser.feed(b"\x00\xff\xff" + bytes(bad) + echo + good[:6] + good)
    assert out == [Packet(5, 0, b"\x10\x20")]
    assert parser.corrupt == 2 and len(parser) == 0
    servo_side = p2.Packet2Parser(status=False)
    assert servo_side.feed(good + echo) == [Packet(5, 0x02, b"\x84\x00\x04\x00")]


def test_error_byte_of_protocol_2() -> None:
    assert decode_error2(0) == []
    assert decode_error2(0x80) == ["ALERT"]
    assert decode_error2(0x84) == ["DATA_RANGE", "ALERT"]
    assert PROTOCOL2.alert(0x81) and not PROTOCOL2.alert(0x01) and not PROTOCOL1.alert(0xFF)


def test_codec_packets() -> None:
    assert PROTOCOL1.read(3, 36, 2) == encode_instruction(3, 0x02, b"\x24\x02")
    assert PROTOCOL1.write(3, 30, b"\x00\x02") == encode_instruction(3, 0x03, b"\x1e\x00\x02")
    assert PROTOCOL2.read(3, 132, 4) == sdk_tx(3, 0x02, b"\x84\x00\x04\x00")
    assert PROTOCOL2.write(3, 116, b"\x00\x08\x00\x00") == sdk_tx(
        3, 0x03, b"\x74\x00\x00\x08\x00\x00")
    assert PROTOCOL2.sync_read(132, 4, [1, 2], fast=True) == sdk_tx(
        0xFE, 0x8A, b"\x84\x00\x04\x00\x01\x02")
    assert PROTOCOL2.bulk_read([(1, 132, 4), (2, 126, 2)]) == sdk_tx(
        0xFE, 0x92, b"\x01\x84\x00\x04\x00\x02\x7e\x00\x02\x00")
    assert PROTOCOL2.bulk_write([(1, 65, b"\x01")]) == sdk_tx(
        0xFE, 0x93, b"\x01\x41\x00\x01\x00\x01")
    assert PROTOCOL2.reboot(4) == sdk_tx(4, 0x08, b"")
    assert PROTOCOL1.bulk_read([(1, 36, 2)]) == encode_instruction(0xFE, 0x92, b"\x00\x02\x01\x24")
    assert PROTOCOL2.usual_reply(p2.encode_status(3, 0, b"\x01\x02"), 3, 2) == (0, b"\x01\x02")
    assert PROTOCOL2.usual_reply(p2.encode_status(3, 0, b"\x01\x02"), 4, 2) is None
    assert PROTOCOL1.usual_reply(encode_status(3, 0x20, b"\x01\x02"), 3, 2) == (0x20, b"\x01\x02")
    with pytest.raises(UnsupportedInstruction, match=r"Protocol 1\.0 has no sync read"):
        PROTOCOL1.sync_read(36, 2, [1])
    with pytest.raises(UnsupportedInstruction, match=r"no reboot$"):
        PROTOCOL1.reboot(1)
    with pytest.raises(ValueError, match=r"servo id 253 outside 0\.\.252"):
        PROTOCOL2.read(253, 0, 1)


def test_the_protocol_role_offers_both_codecs() -> None:
    pm = PluginManager()
    assert {"1", "2"} <= set(pm.names("protocol"))
    assert pm.create("protocol", "2") is PROTOCOL2
    assert pm.create("protocol", "1") is PROTOCOL1


def test_a_whole_packet_sums_to_the_checksum_constant_exactly_when_its_checksum_holds() -> None:
    # the usual-reply check sums the whole packet instead of slicing its body out
    import random

    from hexa.protocol.packet import checksum, checksum_holds

    rng = random.Random(19)
    for _ in range(2000):
        body = bytes(rng.randrange(256) for _ in range(rng.randrange(2, 10)))
        last = rng.choice([checksum(body), rng.randrange(256)])
        packet = b"\xff\xff" + body + bytes((last,))
        assert checksum_holds(packet) == (checksum(body) == last)
