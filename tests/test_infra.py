"""The shared infrastructure: validated configuration helpers, the verified cache, the CLI."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from selfhelp_env import _config
from selfhelp_env.cache import Cache


@dataclasses.dataclass(frozen=True)
class _Demo:
    n: int = 1
    p: float = 0.5

    def __post_init__(self):
        _config.check_int("n", self.n, 1, 10)
        _config.check_prob("p", self.p)


_TABLE = {"paper": {"n": 10}, "small": {"n": 5}, "tiny": {"n": 1}}


def test_from_preset_applies_overrides_and_rejects_unknown_fields():
    assert _config.from_preset(_Demo, _TABLE, "small", {}).n == 5
    assert _config.from_preset(_Demo, _TABLE, "tiny", {"p": 0.25}) == _Demo(1, 0.25)
    with pytest.raises(ValueError, match="unknown _Demo field"):
        _config.from_preset(_Demo, _TABLE, "tiny", {"q": 1})
    with pytest.raises(ValueError, match="preset='huge'.*paper, small, tiny"):
        _config.from_preset(_Demo, _TABLE, "huge", {})


@pytest.mark.parametrize("value", [0, 11, 2.5, True, "3"])
def test_check_int_names_argument_value_and_range(value):
    with pytest.raises(ValueError, match=r"n=.*\[1, 10\]"):
        _config.check_int("n", value, 1, 10)


@pytest.mark.parametrize("value", [-0.1, 1.5, float("nan"), float("inf"), "x"])
def test_check_prob_rejects(value):
    with pytest.raises(ValueError, match="p="):
        _config.check_prob("p", value)


def test_config_key_is_stable_and_sensitive():
    assert _config.config_key(_Demo(2), 3) == _config.config_key(_Demo(2), 3)
    assert _config.config_key(_Demo(2), 3) != _config.config_key(_Demo(2), 4)
    assert _config.config_key(_Demo(2, 0.1)) != _config.config_key(_Demo(2, 0.1000001))


def test_cache_round_trip_and_get_or_build(tmp_path):
    cache = Cache(tmp_path)
    arrays = {"a": np.arange(12, dtype=np.int32).reshape(3, 4), "b": np.linspace(0, 1, 5)}
    cache.save("demo", "k1", arrays, {"x": 1})
    got, meta = cache.load("demo", "k1")
    assert meta == {"x": 1}
    for k in arrays:
        np.testing.assert_array_equal(got[k], arrays[k])
        assert got[k].dtype == arrays[k].dtype
    calls = []

    def build():
        calls.append(1)
        return {"z": np.ones(3)}, {}

    cache.get_or_build("demo", "k2", build)
    cache.get_or_build("demo", "k2", build)
    assert len(calls) == 1


def test_cache_detects_corrupt_and_partial_entries(tmp_path):
    cache = Cache(tmp_path)
    cache.save("demo", "k", {"a": np.arange(1000)}, {})
    data = tmp_path / "demo" / "k.npz"
    raw = bytearray(data.read_bytes())
    raw[-100] ^= 0xFF
    data.write_bytes(bytes(raw))
    assert cache.load("demo", "k") is None
    assert not data.exists()  # corrupt entry removed, to be rebuilt
    # a data file without its manifest (a write that died half-way) is not read
    cache.save("demo", "k", {"a": np.arange(5)}, {})
    (tmp_path / "demo" / "k.json").unlink()
    assert cache.load("demo", "k") is None
    # a manifest that is not JSON
    cache.save("demo", "k", {"a": np.arange(5)}, {})
    (tmp_path / "demo" / "k.json").write_text("{not json")
    assert cache.load("demo", "k") is None


def test_disabled_cache_never_stores(tmp_path):
    cache = Cache(tmp_path, enabled=False)
    cache.save("demo", "k", {"a": np.arange(3)}, {})
    assert cache.load("demo", "k") is None
    assert not (tmp_path / "demo").exists()


def test_cli_lists_every_subcommand(capsys):
    from selfhelp_env import cli

    with pytest.raises(SystemExit) as exc:
        cli.main(["--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    for name in cli.COMMANDS:
        assert name in out


def test_env_is_registered():
    import gymnasium

    import selfhelp_env  # noqa: F401

    assert "SelfHelp/SamplingSet-v0" in gymnasium.registry
    assert json.dumps(selfhelp_env.PRESETS)
