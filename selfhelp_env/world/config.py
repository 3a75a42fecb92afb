"""World configuration: a frozen, validated dataclass with the presets of NOTES.md."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

from selfhelp_env import _config

WORLD_NAMES = ("urban", "college", "citycentre")
LAYOUTS = ("journeys", "towns", "legacy")
STRICT_HEADING_DEG = 45.0  # view directions of a strict ground-truth pair differ by less than this
THEMES = ("brick", "modern", "medieval", "plaster", "shops", "park", "plaza")
#: How a journey of world v3 moves between its districts (:func:`selfhelp_env.world.journeys.journey_plan`)
JOURNEY_SCHEDULES = ("recurring", "markov")

#: World v3 (``layout="journeys"``, the default): one shared repository per ``repository_seed``,
#: journeys of ``n_sections`` drives through ``journey_kinds`` district kinds.
PRESETS: dict[str, dict[str, Any]] = {
    "paper": dict(width=320, height=240, n_urban=2800, n_college=564, n_citycentre=2474, n_sections=10,
                  route_spacing=1.5, gt_window=10, gt_tolerance_radius=6.0, shard_size=280),
    "small": dict(width=320, height=240, n_urban=2000, n_college=120, n_citycentre=800, n_sections=20,
                  route_spacing=6.0, gt_window=3, gt_tolerance_radius=11.0, shard_size=250),
    "tiny": dict(width=160, height=120, n_urban=120, n_college=30, n_citycentre=80, n_sections=4,
                 route_spacing=10.0, gt_window=2, gt_tolerance_radius=14.0, texture_share=0.25, shard_size=60,
                 revisit_lateral=0.3, revisit_yaw_deg=3.0, journey_kinds=3),
    # a city-scale repository (20,000 images, 80 shards) and journeys of the paper's route length in
    # 20 sections (SamplingSet-v2's episodes); the paper's image size, spacing and ground truth
    "city": dict(width=320, height=240, n_urban=20_000, n_college=564, n_citycentre=2474, n_sections=20,
                 route_spacing=1.5, gt_window=10, gt_tolerance_radius=6.0, shard_size=250),
}

#: The earlier worlds' sizes (``layout="towns"``, world-v4, and ``layout="legacy"``): every scenario
#: seed renders its own repository, route and college set. ``from_preset`` uses them for those layouts.
_EARLIER_REVISITS = dict(revisit_lateral=0.3, revisit_yaw_deg=3.0)
EARLIER_PRESETS: dict[str, dict[str, Any]] = {
    "paper": dict(width=320, height=240, n_urban=2800, n_college=564, n_citycentre=2474, n_sections=10,
                  route_spacing=1.5, gt_window=10, gt_tolerance_radius=5.0, **_EARLIER_REVISITS),
    "small": dict(width=320, height=240, n_urban=400, n_college=120, n_citycentre=400, n_sections=10,
                  route_spacing=3.0, gt_window=6, gt_tolerance_radius=7.0, **_EARLIER_REVISITS),
    "tiny": dict(width=160, height=120, n_urban=60, n_college=30, n_citycentre=60, n_sections=3,
                 route_spacing=6.0, gt_window=3, gt_tolerance_radius=10.0, texture_share=0.25, **_EARLIER_REVISITS),
}


_CAMERA_FIELDS = ("width", "height", "camera_height", "fovy", "view_distance", "block", "street_width", "texture_share",
                  "repository_seed", "layout", "junction_views")
_ROLE_FIELDS = {
    "repository": ("n_urban", "shard_size", "repo_spacing", "repository_weights"),
    "college": ("n_college", "repo_spacing"),
    "route": ("n_citycentre", "n_sections", "route_spacing", "gt_radius", "gt_window", "gt_tolerance_radius",
              "gt_tolerance_deg", "revisit_lateral", "revisit_yaw_deg", "journey_kinds"),
}
#: route fields that enter the route's cache key only when they differ from their default, so the
#: journeys rendered before they existed keep their keys
_ROUTE_FIELDS_IF_SET = ("journey_schedule", "journey_kinds_max")


@dataclass(frozen=True)
class WorldConfig:
    """Sizes and camera of the simulated worlds.

    Image counts: ``n_urban`` (repository, images ``repo_spacing`` apart along its streets),
    ``n_college`` (same spacing), ``n_citycentre`` (the observed route, one image every
    ``route_spacing`` metres, split into ``n_sections`` equal sections). Ground truth pairs are
    route images within ``gt_radius`` metres looking at the same side, more than ``gt_window``
    images apart. The tolerant ground truth (``ImageSet.tolerant_pairs``) widens this to
    ``gt_tolerance_radius`` metres and ``gt_tolerance_deg`` degrees of heading (at least
    ``gt_radius + route_spacing + revisit_lateral``, so the neighbouring frames of a true revisit
    count; :func:`selfhelp_env.world.groundtruth.pose_pairs` is the rule). Revisits are driven ``revisit_lateral`` metres and ``revisit_yaw_deg`` degrees
    off the first pass, in other light. Geoms farther than ``view_distance`` are culled.

    World v3 (``layout="journeys"``, the default; :mod:`selfhelp_env.world.journeys`): one
    repository per ``repository_seed``, shared by every journey, rendered in shards of at most
    ``shard_size`` images, mixing the district kinds of the table ``style_table`` (``""``:
    ``assets/districts.json``) with ``repository_weights`` (empty: the table's); a journey (the
    scenario seed) drives ``n_sections`` sections through ``journey_kinds`` kinds
    (``journey_schedule="recurring"``, SamplingSet-v2's journeys), or, with
    ``journey_schedule="markov"`` (SamplingSet-v3's), through 2..``journey_kinds_max`` kinds in
    sections of 0.5-1.5 times ``n_citycentre / n_sections`` images, their order a seeded Markov
    chain (:func:`~selfhelp_env.world.journeys.journey_plan`). Without
    ``junction_views`` neither the repository nor a journey takes images inside junctions, whose
    views down the cross street look alike in every district (``layout="towns"`` ignores it).

    World v2 (``layout="towns"``, world-v4): towns of the styles of the style table
    ``style_table`` (``""``: ``assets/styles.json``), rendered per scenario seed. The repository
    (``urban``) is a mixture of every style with ``repository_weights`` (pairs ``(style, weight)``
    or a dict; empty: the table's), the route (``citycentre``) moves through the styles of
    ``route_schedule`` section by section (empty: the table's); see
    :mod:`selfhelp_env.world.towns`. ``from_preset`` gives the earlier layouts their own sizes
    (:data:`EARLIER_PRESETS`). ``texture_share`` is the share of each texture kind's
    instances (the table's ``count``; in the legacy layout, the pool's) that are generated, at
    least one; the instances kept are the first ones, with the same pixels (``tiny`` uses a
    quarter: texture synthesis was half of a tiny build). ``layout="legacy"`` is the
    single-generator world of the first results (themes of :data:`THEMES`; the style fields are
    ignored).
    """

    width: int = 320
    height: int = 240
    n_urban: int = 2000
    n_college: int = 120
    n_citycentre: int = 800
    n_sections: int = 20
    repo_spacing: float = 10.0
    route_spacing: float = 6.0
    gt_radius: float = 3.0
    gt_window: int = 3
    gt_tolerance_radius: float = 11.0
    gt_tolerance_deg: float = 60.0
    revisit_lateral: float = 1.5
    revisit_yaw_deg: float = 10.0
    camera_height: float = 1.6
    fovy: float = 45.0
    view_distance: float = 70.0
    block: float = 32.0
    street_width: float = 18.0
    layout: str = "journeys"
    style_table: str = ""
    repository_weights: tuple = ()
    route_schedule: tuple = ()
    texture_share: float = 1.0
    repository_seed: int = 0
    shard_size: int = 250
    journey_kinds: int = 4
    junction_views: bool = False
    journey_schedule: str = field(default="recurring", metadata={_config.KEY_OMITS_DEFAULT: True})
    journey_kinds_max: int = field(default=0, metadata={_config.KEY_OMITS_DEFAULT: True})

    PRESETS = PRESETS  # class attribute, not a field

    def __post_init__(self) -> None:
        c = _config
        checked: dict[str, Any] = dict(
            width=c.check_int("width", self.width, 32, 2048),
            height=c.check_int("height", self.height, 24, 2048),
            n_urban=c.check_int("n_urban", self.n_urban, 1, 100_000),
            n_college=c.check_int("n_college", self.n_college, 1, 100_000),
            n_sections=c.check_int("n_sections", self.n_sections, 1, 1000),
        )
        checked.update(
            n_citycentre=c.check_int("n_citycentre", self.n_citycentre, 2 * checked["n_sections"], 100_000),
            repo_spacing=c.check_float("repo_spacing", self.repo_spacing, 1.0, 100.0),
            route_spacing=c.check_float("route_spacing", self.route_spacing, 0.25, 20.0),
            gt_radius=c.check_float("gt_radius", self.gt_radius, 0.0, 50.0, lo_open=True),
            gt_window=c.check_int("gt_window", self.gt_window, 0, 10_000),
            revisit_lateral=c.check_float("revisit_lateral", self.revisit_lateral, 0.0, 3.0),
            revisit_yaw_deg=c.check_float("revisit_yaw_deg", self.revisit_yaw_deg, 0.0, 30.0),
            camera_height=c.check_float("camera_height", self.camera_height, 0.2, 10.0),
            fovy=c.check_float("fovy", self.fovy, 10.0, 120.0),
            view_distance=c.check_float("view_distance", self.view_distance, 10.0, 1000.0),
            block=c.check_float("block", self.block, 16.0, 200.0),
            street_width=c.check_float("street_width", self.street_width, 8.0, 60.0),
            texture_share=c.check_float("texture_share", self.texture_share, 0.0, 1.0, lo_open=True),
            repository_seed=c.check_int("repository_seed", self.repository_seed, 0, 2**32 - 1),
            shard_size=c.check_int("shard_size", self.shard_size, 8, 100_000),
            journey_kinds=c.check_int("journey_kinds", self.journey_kinds, 1, 1000),
        )
        checked.update(
            gt_tolerance_radius=c.check_float("gt_tolerance_radius", self.gt_tolerance_radius, checked["gt_radius"], 100.0),
            gt_tolerance_deg=c.check_float("gt_tolerance_deg", self.gt_tolerance_deg, STRICT_HEADING_DEG, 180.0),
        )
        checked["layout"] = c.check_choice("layout", self.layout, LAYOUTS)
        checked["journey_schedule"] = c.check_choice("journey_schedule", self.journey_schedule, JOURNEY_SCHEDULES)
        checked["journey_kinds_max"] = c.check_int("journey_kinds_max", self.journey_kinds_max, 0, 1000)
        if checked["journey_schedule"] == "markov" and checked["journey_kinds_max"] < 2:
            raise ValueError(f"journey_kinds_max={self.journey_kinds_max!r} must be at least 2 with "
                             "journey_schedule='markov' (its journeys visit 2..journey_kinds_max kinds)")
        if not isinstance(self.junction_views, bool):
            raise ValueError(f"junction_views={self.junction_views!r} must be True or False")
        if not isinstance(self.style_table, str):
            raise ValueError(f"style_table={self.style_table!r} must be a path string ('' for the packaged table)")
        weights = self.repository_weights
        weights = tuple(weights.items()) if isinstance(weights, dict) else tuple(tuple(p) for p in weights)
        for pair in weights:
            if len(pair) != 2 or not isinstance(pair[0], str):
                raise ValueError(f"repository_weights={self.repository_weights!r} must be (style, weight) pairs or a dict")
        checked["repository_weights"] = tuple(sorted((s_, c.check_float(f"repository_weights[{s_!r}]", w, 0.0, 1e6))
                                                     for s_, w in weights))
        if weights and sum(w for _, w in checked["repository_weights"]) <= 0:
            raise ValueError(f"repository_weights={self.repository_weights!r}: the weights must not all be 0")
        schedule = (self.route_schedule,) if isinstance(self.route_schedule, str) else tuple(self.route_schedule)
        if not all(isinstance(s_, str) and s_ for s_ in schedule):
            raise ValueError(f"route_schedule={self.route_schedule!r} must be a sequence of style names")
        checked["route_schedule"] = schedule
        for name, value in checked.items():  # store the checked (converted) values
            object.__setattr__(self, name, value)

    @classmethod
    def from_preset(cls, preset: str, **overrides: Any) -> WorldConfig:
        """The preset ``paper``, ``small``, ``tiny`` or ``city`` with single fields overridden; with
        ``layout="towns"`` or ``"legacy"`` the earlier worlds' sizes (:data:`EARLIER_PRESETS`, which
        have no ``city``)."""
        table = PRESETS if overrides.get("layout", "journeys") == "journeys" else EARLIER_PRESETS
        if preset not in table and preset in _config.PRESET_NAMES:
            raise ValueError(f"preset={preset!r} has no layout={overrides['layout']!r} world (its repository is the "
                             f"shared one of layout='journeys'); allowed with that layout: {', '.join(table)}")
        return _config.from_preset(cls, table, preset, overrides)

    def part(self, role: str) -> dict[str, Any]:
        """The fields that decide the images of ``role`` in the journeys world (``"repository"``,
        ``"college"`` or ``"route"``): what their cache keys hold, so that a journey's settings do
        not rebuild the shared repository and the repository's size does not re-render journeys."""
        out = {name: getattr(self, name) for name in _CAMERA_FIELDS + _ROLE_FIELDS[role]}
        if role == "route":
            defaults = {f.name: f.default for f in dataclasses.fields(self)}
            out.update({n: getattr(self, n) for n in _ROUTE_FIELDS_IF_SET if getattr(self, n) != defaults[n]})
        return out

    @property
    def shared_repository(self) -> bool:
        """Whether the repository is shared by every scenario seed (world v3) rather than rendered per seed."""
        return self.layout == "journeys"

    def n_images(self, name: str) -> int:
        """Number of images of world ``name``."""
        check_world(name)
        return {"urban": self.n_urban, "college": self.n_college, "citycentre": self.n_citycentre}[name]


def check_world(name: str, arg: str = "name") -> str:
    """Validate a world name; raise ``ValueError`` naming the argument otherwise."""
    if name not in WORLD_NAMES:
        raise ValueError(f"{arg}={name!r} is not a world; allowed: {', '.join(WORLD_NAMES)}")
    return name
