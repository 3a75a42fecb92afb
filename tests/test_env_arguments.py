"""The environments' arguments (selfhelp_env.envs, SamplingSet-v0 and -v1): every bad keyword is
refused at make time, naming it; bad reset options are refused; huge retrieval exponents give valid
draws."""

from __future__ import annotations

import numpy as np
import pytest

# ----------------------------------------------------------------------------------------------
# the environments: every bad keyword is refused at make time, naming it (synthetic source: no
# rendering); huge retrieval exponents give valid draws or a refusal, never a wrong result


ENV_IDS = ("SelfHelp/SamplingSet-v0", "SelfHelp/SamplingSet-v1")
BAD_ENV_KWARGS = [
    ("temperature", "2"),
    ("temperature", 1e308),
    ("temperature", float("nan")),
    ("temperature", -1.0),
    ("sample_cost", float("nan")),
    ("sample_cost", "0.1"),
    ("sample_cost", 1e308),
    ("sample_cost", 1.5),
    ("n_cycles", 0),
    ("n_cycles", 1.5),
    ("budget", 0),
    ("budget", 2.5),
    ("reward", "nope"),
    ("action_mode", "nope"),
    ("max_samples", -1),
]


def _make(env_id, **kw):
    import warnings

    import gymnasium as gym

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # v0 is out of date, on purpose
        return gym.make(env_id, preset="tiny", source="synthetic", **kw)


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("name, value", BAD_ENV_KWARGS, ids=[f"{n}={v!r}" for n, v in BAD_ENV_KWARGS])
def test_env_refuses_bad_keyword_naming_it(env_id, name, value):
    with pytest.raises(ValueError, match=f"{name}="):
        env = _make(env_id, **{name: value})
        env.reset(seed=0)  # (a check deferred to reset would still be before any step)


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("initial", [[1.5], [-1], [10**6], ["3"], [np.float64(2.0)]])
def test_env_reset_refuses_a_non_index_initial_sampling_set(env_id, initial):
    env = _make(env_id)
    with pytest.raises(ValueError, match="initial_sampling_set"):
        env.reset(seed=0, options={"initial_sampling_set": initial})


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("options", ["x", ["scenario_seed"], 3])
def test_env_reset_refuses_options_that_are_not_a_dict(env_id, options):
    env = _make(env_id)
    with pytest.raises(ValueError, match=r"^options=.*must be a dict"):
        env.reset(seed=0, options=options)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_env_huge_but_finite_exponent_draws_valid_images(env_id):
    """A retrieval exponent of 1e300 per word (products finite) makes the multinomial a
    near-delta; every draw must still be a valid repository index, counted once."""
    env = _make(env_id, temperature=1e300, per_word=True)
    obs, info = env.reset(seed=0)
    size = info["sampling_set_size"]
    obs, r, term, trunc, info = env.step(env.unwrapped.paper_action(None, None))
    added = np.asarray(info["added"], dtype=np.int64)
    removed = np.asarray(info["removed"], dtype=np.int64)
    assert np.isfinite(r) and added.size > 0 and (added >= 0).all()
    assert len(set(added.tolist())) == added.size
    assert info["sampling_set_size"] == size + added.size - removed.size  # each image counted once


@pytest.mark.parametrize("kwargs, name", [
    ({"scenario_seeds": "x-y", "source": "synthetic"}, "scenario_seeds"),
    ({"scenario_seeds": "0-2000000", "source": "synthetic"}, "scenario_seeds=.*at most 10,000"),
    ({"source": "folder"}, "repository"),
    ({"source": "folder", "repository": "/nonexistent/selfhelp", "route": "/nonexistent/selfhelp"}, "repository"),
    ({"source": "nope"}, "source"),
], ids=["seeds", "many-seeds", "folder-missing", "folder-nonexistent", "source"])
def test_env_v1_pool_and_folder_arguments_are_named(kwargs, name):
    import warnings

    import gymnasium as gym

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        with pytest.raises(ValueError, match=name):
            gym.make("SelfHelp/SamplingSet-v1", preset="tiny", **kwargs).reset(seed=0)
