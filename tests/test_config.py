"""selfhelp_env._config (exact conversion or refusal of numbers, the stage configs' numeric fields,
output and cache locations) and the seed specs of selfhelp_env.scenario.seeds: bad values are refused
at once with a message that names them."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from selfhelp_env import _config

# ----------------------------------------------------------------------------------------------
# _config: exact conversion or refusal


@pytest.mark.parametrize("value", ["0.7", b"0.7", True, np.bool_(False), None, [0.5], object()])
def test_check_float_refuses_non_numbers_naming_the_field(value):
    with pytest.raises(ValueError, match=r"^p=.*a number .*is required"):
        _config.check_float("p", value, 0.0, 1.0)


@pytest.mark.parametrize("value", ["3", 2.0, 1.5, np.float64(2.0), True, None])
def test_check_int_refuses_strings_bools_and_floats(value):
    with pytest.raises(ValueError, match=r"^idx=.*integer"):
        _config.check_int("idx", value, 0)


@pytest.mark.parametrize("value, expected", [(np.float32(0.25), 0.25), (np.int64(1), 1.0), (np.array(0.5), 0.5), (1, 1.0)])
def test_check_float_accepts_numpy_scalars_and_returns_a_python_float(value, expected):
    got = _config.check_prob("p", value)
    assert type(got) is float and got == expected


@pytest.mark.parametrize("value", [np.int64(3), np.uint8(3), np.array(3), 3])
def test_check_int_accepts_numpy_integers_and_returns_a_python_int(value):
    got = _config.check_int("n", value, 0, 5)
    assert type(got) is int and got == 3


def test_huge_int_is_not_a_finite_float():
    with pytest.raises(ValueError, match="finite"):
        _config.check_float("x", 10**400)


def test_stage_configs_refuse_strings():
    from selfhelp_env.evolution import EvolutionConfig
    from selfhelp_env.fabmap import FabmapConfig

    with pytest.raises(ValueError, match="p_z_given_e='0.7'.*a number"):
        FabmapConfig(p_z_given_e="0.7")
    with pytest.raises(ValueError, match="temperature='2'.*a number"):
        EvolutionConfig.from_preset("tiny", temperature="2")


def _config_classes():
    from selfhelp_env.evolution import EvolutionConfig
    from selfhelp_env.fabmap.config import FabmapConfig
    from selfhelp_env.topics.config import TopicConfig
    from selfhelp_env.vision.config import VisionConfig
    from selfhelp_env.world.config import WorldConfig

    return [WorldConfig, VisionConfig, TopicConfig, FabmapConfig, EvolutionConfig]


def _numeric_fields(cls):
    base = cls.from_preset("tiny")
    for f in dataclasses.fields(cls):
        v = getattr(base, f.name)
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            yield base, f.name, v


@pytest.mark.parametrize("cls", _config_classes(), ids=lambda c: c.__name__)
def test_config_numeric_fields_refuse_strings_naming_the_field(cls):
    fields = list(_numeric_fields(cls))
    assert fields, f"{cls.__name__} has no numeric field in its tiny preset?"
    for base, name, v in fields:
        with pytest.raises(ValueError, match=f"{name}="):
            dataclasses.replace(base, **{name: str(v)})


@pytest.mark.parametrize("cls", _config_classes(), ids=lambda c: c.__name__)
def test_config_numeric_fields_store_plain_numbers(cls):
    """A numpy scalar is accepted and stored as a Python int / float (so the cache key and the
    arithmetic downstream do not depend on how the value was given)."""
    for base, name, v in _numeric_fields(cls):
        given = np.int64(v) if isinstance(v, int) else np.float32(v)
        got = getattr(dataclasses.replace(base, **{name: given}), name)
        assert type(got) is type(v), f"{cls.__name__}.{name} stores {type(got).__name__}, not {type(v).__name__}"


# ----------------------------------------------------------------------------------------------
# locations


def _tree(root: Path) -> list[str]:
    return sorted(str(p.relative_to(root)) for p in root.rglob("*"))


def test_check_output_dir(tmp_path):
    (tmp_path / "file").write_text("x")
    before = _tree(tmp_path)
    assert _config.check_output_dir("--out", tmp_path / "new" / "deeper") == tmp_path / "new" / "deeper"
    assert _config.check_output_dir("--out", str(tmp_path)) == tmp_path
    for bad, why in [("", "empty"), (None, "empty"), (tmp_path / "file", "existing file"),
                     (tmp_path / "file" / "sub", "is a file"), ("/proc/x", "not writable"), (3, "directory path")]:
        with pytest.raises(ValueError, match=f"^--out=.*{why}"):
            _config.check_output_dir("--out", bad)
    assert _tree(tmp_path) == before  # the probe leaves nothing behind


def test_check_output_dir_refuses_an_unwritable_place(tmp_path, monkeypatch):
    """Also as root (where chmod does not stop writes): the probe's failure is what counts."""
    import errno
    import tempfile

    def refuse(*a, **k):
        raise OSError(errno.EROFS, "Read-only file system")

    monkeypatch.setattr(tempfile, "mkstemp", refuse)
    with pytest.raises(ValueError, match="--cache-dir=.*not writable.*Read-only"):
        _config.check_cache_dir("--cache-dir", tmp_path / "c")


def test_check_output_file(tmp_path):
    assert _config.check_output_file("--out", tmp_path / "a" / "s.PNG", (".png", ".jpg")) == tmp_path / "a" / "s.PNG"
    for bad, why in [("", "empty"), (tmp_path / "x.txt", "extension '.txt'; allowed: .png, .jpg"),
                     (tmp_path, "no extension"), ("/proc/x.png", "not writable")]:
        with pytest.raises(ValueError, match=why):
            _config.check_output_file("--out", bad, (".png", ".jpg"))
    (tmp_path / "d.png").mkdir()
    with pytest.raises(ValueError, match="existing directory"):
        _config.check_output_file("--out", tmp_path / "d.png", (".png",))
    assert not (tmp_path / "a").exists()


def test_check_cache_dir_default_follows_the_environment(tmp_path, monkeypatch):
    monkeypatch.setenv("SELFHELP_CACHE", str(tmp_path / "c"))
    assert _config.check_cache_dir("--cache-dir", None) == tmp_path / "c"
    monkeypatch.setenv("SELFHELP_CACHE", "/proc/c")
    with pytest.raises(ValueError, match=r"^--cache-dir is not given and its default, \$SELFHELP_CACHE='/proc/c' is not "
                                         r"writable.*allowed: give --cache-dir a writable folder") as exc:
        _config.check_cache_dir("--cache-dir", None)
    assert "(default" not in str(exc.value) and str(exc.value).count("/proc/c") == 1


# ----------------------------------------------------------------------------------------------
# seed specs: bounded, refused at once, naming the argument


@pytest.mark.parametrize("spec, why", [
    ("0-999999999999", "at most 10,000 seeds"),
    (range(10**12), "at most 10,000 seeds"),
    (",".join(["7"] * 20_000), "at most 10,000 seeds"),
    ("1" * 5000, "not a seed spec"),
    ("\u00b2", "not a seed spec"),
    ("3-1", "ends before it starts"),
    ("4294967296-4294967297", "seed 4294967297 above the largest scenario seed 4294967295"),
    ("4294967295-4294967299", "seed 4294967299 above the largest"),
    ([0, 2**32], "seed 4294967296 above the largest scenario seed 4294967295"),
], ids=["range-text", "range", "commas", "digits", "superscript", "backwards", "above-32-bits", "across-32-bits",
        "list-above-32-bits"])
def test_resolve_seeds_refuses_at_once_naming_the_argument(spec, why):
    import time

    from selfhelp_env.scenario import resolve_seeds
    from selfhelp_env.scenario.seeds import MAX_SEEDS

    t = time.perf_counter()
    with pytest.raises(ValueError, match=f"^--pool=.*{why}") as exc:
        resolve_seeds(spec, "--pool")
    assert time.perf_counter() - t < 0.5 and len(str(exc.value)) < 400
    assert len(resolve_seeds(f"5-{5 + MAX_SEEDS - 1}")) == MAX_SEEDS  # the limit itself is allowed
    assert resolve_seeds("4294967294-4294967295") == (2**32 - 2, 2**32 - 1)  # the largest seed too
