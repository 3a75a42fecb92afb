"""Gymnasium environments of selfhelp-env: ``SelfHelp/SamplingSet-v0`` (:mod:`.sampling_set_v0`,
one scenario), ``-v1`` (:mod:`.sampling_set_v1`, a pool of scenarios and an on-board budget) and
``-v2`` and ``-v3`` (:mod:`.journey_env`, journeys scored online with a compact budget; one class,
the versions its registered keyword arguments).

The package root registers them with string entry points (Gymnasium's convention), so
``import selfhelp_env`` imports no environment. The names here are what the layers above use:
the scenario arrays behind an env (:func:`get_backend`, :func:`get_pool`) and the loop-closure
numbers an env reports (:data:`FRACTION_KEYS`, :func:`pr_curve`).
"""

from selfhelp_env.envs._backend import EARLIER_WORLD, EnvBackend, clear_backends, get_backend, get_pool
from selfhelp_env.envs._metrics import FRACTION_KEYS, pr_curve

__all__ = ["EARLIER_WORLD", "EnvBackend", "FRACTION_KEYS", "clear_backends", "get_backend", "get_pool", "pr_curve"]
