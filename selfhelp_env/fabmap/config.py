"""Configuration of the FAB-MAP stage: detector model, observation model, new-place term,
loop-closure exclusion window, posterior smoothing and openFABMAP's simple motion model."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from selfhelp_env import _config

MODELS = ("chowliu", "naive")
NEW_PLACE = ("sampled", "meanfield")

#: Preset settings (NOTES.md): the paper's detector p(z=1|e=1) = 1 - 0.39 = 0.61, p(z=1|e=0) = 0.
#: ``exclude_window`` equals the world presets' ``gt_window`` (ground-truth pairs are more than
#: that many images apart), so no ground-truth pair is excluded from scoring.
PRESETS: dict[str, dict[str, Any]] = {
    "paper": dict(p_z_given_e=0.61, p_z_given_not_e=0.0, model="chowliu", new_place="sampled", exclude_window=10),
    "small": dict(p_z_given_e=0.61, p_z_given_not_e=0.0, model="chowliu", new_place="sampled", exclude_window=6),
    "tiny": dict(p_z_given_e=0.61, p_z_given_not_e=0.0, model="chowliu", new_place="sampled", exclude_window=3),
    "city": dict(p_z_given_e=0.61, p_z_given_not_e=0.0, model="chowliu", new_place="sampled", exclude_window=10),
}

#: openFABMAP's defaults (and the settings of ``reference/openfabmap/conformance.npz``): use as
#: ``FabmapConfig.from_preset("paper", **OPENFABMAP_SETTINGS)``.
OPENFABMAP_SETTINGS: dict[str, Any] = dict(
    p_z_given_e=0.39, p_z_given_not_e=0.0, exclude_window=0, smoothing=0.99, p_new=0.9, motion_bias=0.5
)


@dataclass(frozen=True)
class FabmapConfig:
    """Settings of the FAB-MAP observation model and posterior.

    The defaults equal the ``small`` preset (``FabmapConfig() == FabmapConfig.from_preset("small")``).

    Attributes
    ----------
    p_z_given_e:
        Detector model ``PzGe`` = p(z=1 | e=1), the probability that a word present in the scene
        is detected. The paper's p(z=0|e=1) = 0.39 gives 0.61 (the presets); openFABMAP's default
        is 0.39.
    p_z_given_not_e:
        Detector model ``PzGNe`` = p(z=1 | e=0), the false-detection probability (paper: 0).
        Must satisfy ``0 <= p_z_given_not_e < p_z_given_e <= 1`` (an uninformative or inverted
        detector, ``PzGe <= PzGNe``, is rejected), and the perfectly reliable detector
        ``PzGe = 1, PzGNe = 0`` is rejected too: it gives observations of probability 0
        (log-likelihood -inf) at every location that lacks one query word.
    model:
        ``"chowliu"`` (Chow-Liu tree observation model, FAB-MAP) or ``"naive"`` (naive Bayes:
        words independent given the location).
    new_place:
        ``"sampled"``: the new-place likelihood is the mean of p(Z | L_s) over a sampling set
        (paper Eq. 13); ``"meanfield"``: the training marginals stand in for a new place's
        generator probabilities (openFABMAP ``MEAN_FIELD``).
    exclude_window:
        In loop-closure evaluation, a query image i is not matched against the
        ``exclude_window`` images taken just before it (i - w .. i - 1): overlapping neighbours
        are not loop closures. 0 scores against every earlier image (openFABMAP "All" mode).
    smoothing:
        openFABMAP's ``sFactor``: the posterior is smoothed as ``s * p + (1 - s) / (n + 1)`` over
        the n candidate locations and the new place; 1 disables smoothing.
    motion_model:
        Use openFABMAP's simple motion model (``MOTION_MODEL``) instead of a uniform prior: the
        prior of location j is ``(2 (1 - bias) p'_{j-1} + p'_j + 2 bias p'_{j+1}) / 3`` from the
        previous query's posterior p', and the new place has prior ``p_new``. The paper uses a
        uniform prior (False).
    p_new:
        openFABMAP's ``Pnew``: new-place prior of the motion model.
    motion_bias:
        openFABMAP's ``mBias``: forward bias of the motion model (0.5 = symmetric).
    """

    p_z_given_e: float = 0.61
    p_z_given_not_e: float = 0.0
    model: str = "chowliu"
    new_place: str = "sampled"
    exclude_window: int = 6
    smoothing: float = 0.99
    motion_model: bool = False
    p_new: float = 0.9
    motion_bias: float = 0.5

    def __post_init__(self) -> None:
        pzge = _config.check_prob("p_z_given_e", self.p_z_given_e)
        pzgne = _config.check_prob("p_z_given_not_e", self.p_z_given_not_e)
        if not pzgne < pzge:
            raise ValueError(
                f"p_z_given_e={self.p_z_given_e!r} must be greater than p_z_given_not_e={self.p_z_given_not_e!r}: "
                "an uninformative (equal) or inverted detector model makes every location equally likely; "
                "allowed: 0 <= p_z_given_not_e < p_z_given_e <= 1"
            )
        if pzge == 1.0 and pzgne == 0.0:
            raise ValueError(
                "p_z_given_e=1.0 with p_z_given_not_e=0.0 is a perfectly reliable detector, which gives "
                "observations of probability 0 at any location missing a query word; allowed: p_z_given_e < 1 "
                "or p_z_given_not_e > 0"
            )
        _config.set_checked(
            self,
            p_z_given_e=pzge,
            p_z_given_not_e=pzgne,
            model=_config.check_choice("model", self.model, MODELS),
            new_place=_config.check_choice("new_place", self.new_place, NEW_PLACE),
            exclude_window=_config.check_int("exclude_window", self.exclude_window, 0),
            smoothing=_config.check_float("smoothing", self.smoothing, 0.0, 1.0, lo_open=True),
            motion_model=bool(_config.check_choice("motion_model", self.motion_model, (True, False))),
            p_new=_config.check_float("p_new", self.p_new, 0.0, 1.0, lo_open=True, hi_open=True),
            motion_bias=_config.check_prob("motion_bias", self.motion_bias),
        )

    def check_evolution_settings(self) -> FabmapConfig:
        """Raise ``ValueError`` naming any setting the sampling-set evolution (Algorithm 1 and its
        loop-closure scoring, :mod:`selfhelp_env.evolution`) cannot honour; returns ``self``.

        The evolution scores loop closures with the paper's uniform prior and the sampled
        new-place term (Eq. 13) over the sampling set, ranked by log posterior odds. So
        ``motion_model=True``, ``new_place="meanfield"`` (independent of the sampling set) and
        non-default ``p_new``, ``motion_bias`` (read only by the motion model) or ``smoothing``
        (changes the probabilities, never the ranking) would change nothing there; they are
        refused instead of ignored. :func:`~selfhelp_env.fabmap.sequential_posterior` honours them.
        """
        if self.motion_model:
            raise ValueError("motion_model=True is not supported by the sampling-set evolution, which scores with the "
                             "paper's uniform prior; allowed there: motion_model=False (sequential_posterior honours it)")
        if self.new_place != "sampled":
            raise ValueError(f"new_place={self.new_place!r} is not supported by the sampling-set evolution: its "
                             "new-place term is the sampled one over the sampling set (Eq. 13); allowed there: 'sampled'")
        defaults = {f.name: f.default for f in dataclasses.fields(self)}
        for name, why in (("p_new", "is read only by the motion model"),
                          ("motion_bias", "is read only by the motion model"),
                          ("smoothing", "changes sequential_posterior's probabilities, never the log-odds ranking "
                                        "the evolution scores with")):
            if getattr(self, name) != defaults[name]:
                raise ValueError(f"{name}={getattr(self, name)!r} {why}; the sampling-set evolution cannot honour it; "
                                 f"allowed there: {name}={defaults[name]!r}")
        return self

    @classmethod
    def from_preset(cls, preset: str, **overrides: Any) -> FabmapConfig:
        """The preset's settings (``"paper"``, ``"small"``, ``"tiny"``) with ``overrides`` applied."""
        return _config.from_preset(cls, PRESETS, preset, overrides)

    @property
    def PzGe(self) -> float:  # noqa: N802 (openFABMAP's name)
        """Alias of :attr:`p_z_given_e` (openFABMAP's name)."""
        return self.p_z_given_e

    @property
    def PzGNe(self) -> float:  # noqa: N802
        """Alias of :attr:`p_z_given_not_e` (openFABMAP's name)."""
        return self.p_z_given_not_e
