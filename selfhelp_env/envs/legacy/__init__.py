"""The earlier environments, kept so that their results rerun: ``SelfHelp/SamplingSet-v0``
(:mod:`.sampling_set_v0`, one scenario) and ``-v1`` (:mod:`.sampling_set_v1`, a pool of scenarios
and an on-board budget), both runs of improvement cycles over one whole route of world-v4
(:data:`EARLIER_WORLD`, a repository per scenario seed). They sit on the env base
(:class:`selfhelp_env.envs._base.SelfHelpEnv`) beside the current journey env; what the two share
on top of it is :mod:`._route_cycle`. The names here are what the layers above use: the scenario
arrays behind them (:func:`get_backend`, :func:`get_pool`).
"""

from selfhelp_env.envs.legacy._backend import EARLIER_WORLD, EnvBackend, clear_backends, get_backend, get_pool

__all__ = ["EARLIER_WORLD", "EnvBackend", "clear_backends", "get_backend", "get_pool"]
