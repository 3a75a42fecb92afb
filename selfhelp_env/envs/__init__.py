"""Gymnasium environments of selfhelp-env. The current one is :class:`~.journey_env.JourneyEnv`
(``SelfHelp/SamplingSet-v2`` and ``-v3``: journeys scored online with a compact budget; one class,
the versions its registered keyword arguments). The earlier ``-v0`` and ``-v1`` are in
:mod:`.legacy`.

The package root registers them with string entry points (Gymnasium's convention), so
``import selfhelp_env`` imports no environment. The names here are what the layers above use:
the loop-closure numbers an env reports (:data:`FRACTION_KEYS`, :func:`pr_curve`).
"""

from selfhelp_env.envs._metrics import FRACTION_KEYS, pr_curve

__all__ = ["FRACTION_KEYS", "pr_curve"]
