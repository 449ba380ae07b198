from __future__ import annotations

import pytest

from hexa.errors import ConfigError
from hexa.faults import FaultInjector, FaultSpec, TimedFault
from hexa.protocol.packet import PacketParser, encode_status


def test_parse_command_line_spec() -> None:
    spec = FaultSpec.parse("corrupt=0.02,drop=0.01,silence=5@3.0,overload=7@1,delay=0.5")
    assert spec.corrupt_rate == 0.02 and spec.drop_rate == 0.01 and spec.delay_ms == 0.5
    assert spec.silence == (TimedFault(5, 3.0),)
    assert spec.overload == (TimedFault(7, 1.0),)


@pytest.mark.parametrize(
    ("text", "needle"),
    [("corrupt", "NAME=VALUE"), ("bogus=1", "unknown fault 'bogus'"), ("drop=x", "bad value"),
     ("drop=2", "faults.drop_rate")],
)
def test_parse_errors_name_the_problem(text: str, needle: str) -> None:
    with pytest.raises(ConfigError, match=needle):
        FaultSpec.parse(text)


def test_from_mapping_and_unknown_servo() -> None:
    spec = FaultSpec.from_mapping({"silence": [{"id": 30, "at_s": 5.0}]})
    with pytest.raises(ConfigError, match=r"faults.silence\[0\].id"):
        spec.check_ids(range(1, 19))


def test_injector_is_deterministic_and_corrupts_checksums() -> None:
    spec = FaultSpec(corrupt_rate=0.3, drop_rate=0.1)
    reply = encode_status(3, 0, b"\x00\x02")
    runs = []
    for _ in range(2):
        inj = FaultInjector(spec, seed=42)
        runs.append([inj.apply(3, reply, 0.0)[0] for _ in range(500)])
    assert runs[0] == runs[1]
    lost = sum(r is None for r in runs[0])
    changed = [r for r in runs[0] if r is not None and r != reply]
    assert 20 < lost < 80 and 100 < len(changed) < 200
    for r in changed:  # one flipped bit never frames as a valid packet
        assert PacketParser().feed(r) == []


def test_silence_starts_at_its_time() -> None:
    inj = FaultInjector(FaultSpec(silence=(TimedFault(5, 3.0),)), t0=10.0)
    reply = encode_status(5, 0)
    assert inj.apply(5, reply, 12.9)[0] == reply
    assert inj.apply(5, reply, 13.0)[0] is None
    assert inj.apply(6, reply, 20.0)[0] == reply
