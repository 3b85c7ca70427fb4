"""Typed configuration: every error names the dotted key."""
from dataclasses import dataclass

import pytest

from ascento_core.config import ConfigError, describe, field, load_config, load_config_file, one_of, positive


@dataclass
class Inner:
    rate_hz: float = field(200.0, "sample rate", check=positive)


@dataclass
class Outer:
    mode: str = field("realtime", "clock mode", check=one_of("realtime", "lockstep"))
    seed: int = field(0, "random seed")
    inner: Inner = field(Inner(), "nested section")
    gains: list[float] = field([1.0, 2.0], "a list")


def test_defaults_and_values():
    cfg = load_config(Outer, {"mode": "lockstep", "inner": {"rate_hz": 100}})
    assert cfg.mode == "lockstep" and cfg.inner.rate_hz == 100.0 and cfg.seed == 0
    assert cfg.gains == [1.0, 2.0]


@pytest.mark.parametrize("mapping, message", [
    ({"mdoe": "x"}, "mdoe: unknown key"),
    ({"mode": "fast"}, "mode: must be one of"),
    ({"seed": 1.5}, "seed: expected an integer"),
    ({"seed": True}, "seed: expected an integer"),
    ({"inner": {"rate_hz": -1}}, "inner.rate_hz: must be > 0"),
    ({"inner": {"rate": 1}}, "inner.rate: unknown key"),
    ({"gains": [1, "a"]}, r"gains\[1\]: expected a number"),
])
def test_errors_name_the_key(mapping, message):
    with pytest.raises(ConfigError, match=message):
        load_config(Outer, mapping)


def test_file_errors_name_file_and_key(tmp_path):
    path = tmp_path / "sim.yaml"
    path.write_text("sim:\n  inner:\n    rate_hz: 0\n")
    with pytest.raises(ConfigError, match=r"sim.yaml: inner.rate_hz: must be > 0"):
        load_config_file(Outer, path, section="sim")
    with pytest.raises(ConfigError, match="section 'policy' missing"):
        load_config_file(Outer, path, section="policy")
    assert load_config_file(Outer, path, section="sim", overrides={"inner": {"rate_hz": 5}}).inner.rate_hz == 5


def test_describe_lists_every_key_with_help():
    rows = {key: help for key, _, help in describe(Outer)}
    assert rows["inner.rate_hz"] == "sample rate" and rows["mode"] == "clock mode"
