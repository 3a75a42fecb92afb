"""``ImageSet`` and ``render_world``: a named world rendered to images with poses and ground truth,
cached on disk under a key of (config, name, seed, version)."""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from tqdm.auto import tqdm

from selfhelp_env import _config
from selfhelp_env.cache import Cache, as_cache
from selfhelp_env.world import folder, journeys, styled_blocks, towns
from selfhelp_env.world.config import THEMES, WORLD_NAMES, WorldConfig, check_world
from selfhelp_env.world.groundtruth import pose_pairs
from selfhelp_env.world.legacy import layout as legacy_layout
from selfhelp_env.world.legacy import scene as legacy_scene
from selfhelp_env.world.mjcf import SceneSpec
from selfhelp_env.world.styles import load_table

log = logging.getLogger(__name__)

#: Version of the images of the earlier worlds, which render their repository, route and college
#: set per scenario seed: the towns world (``layout="towns"``, world v2 in the docs) and the legacy
#: world (:func:`world_key`). A cache-key value: bump it whenever their rendered pixels, poses or
#: ground truth change. ``WORLD_VERSION`` is its first name, kept.
EARLIER_WORLDS_VERSION = "world-v4"
WORLD_VERSION = EARLIER_WORLDS_VERSION
_WORLD_INDEX = {name: i for i, name in enumerate(WORLD_NAMES)}


def _pool_seed(name: str, seed: int) -> int:
    return int(np.random.default_rng([seed, 31, _WORLD_INDEX[name]]).integers(2**31))


def texture_pool(name: str, seed: int, recipes: tuple | None = None, share: float = 1.0, cache: Cache | None = None):
    """The seeded texture pool of world ``name`` (the same for the renderer and the benchmark):
    the legacy kinds, or the style table's ``recipes`` (world v2); ``share`` of each kind's
    instances (``WorldConfig.texture_share``, :func:`~selfhelp_env.world.textures.n_instances`);
    stored in ``cache`` if given."""
    from selfhelp_env.world import textures  # OpenCV draws the textures: loaded when a world is built
    from selfhelp_env.world.legacy import textures as legacy_textures

    if recipes is None:
        return legacy_textures.legacy_pool(_pool_seed(name, seed), share=share, cache=cache)
    # world v2: one texture family per style and scenario seed, shared by the three worlds (a
    # style's towns are built of the same materials; the buildings, tints and layout differ)
    recipes = tuple((kind, gen, textures.n_instances(count, share), params) for kind, gen, count, params in recipes)
    return textures.make_pool(int(np.random.default_rng([seed, 32]).integers(2**31)), recipes, cache=cache)


def scene_seed(name: str, seed: int) -> int:
    """The seed of world ``name``'s scene instances (tints, placements)."""
    return seed * 7 + _WORLD_INDEX[name]


def style_table(config: WorldConfig):
    """The style table of a towns or journeys world (``None`` for the legacy layout)."""
    if config.layout == "legacy":
        return None
    table = load_table(config.style_table or None, config.layout)
    table.check_styles("repository_weights", [s for s, _ in config.repository_weights])
    table.check_styles("route_schedule", config.route_schedule)
    return table


def make_world_scene(name: str, config: WorldConfig, seed: int, timings: dict[str, float] | None = None,
                     cache: Cache | None = None) -> tuple[Any, SceneSpec]:
    """Layout, texture pool and scene spec of world ``name``: ``(layout, spec)``; ``timings``
    receives ``layout_s``, ``textures_s`` and ``scene_s``; textures are stored in ``cache`` if
    given. In the journeys world ``urban`` is sharded (:func:`make_shard_scene`) and ``college``
    depends on ``repository_seed`` only."""
    t0 = time.perf_counter()
    table = style_table(config)
    if table is None:
        layout = legacy_layout.make_layout(name, config, seed)
        t1 = time.perf_counter()
        pool = texture_pool(name, seed, share=config.texture_share, cache=cache)
        t2 = time.perf_counter()
        spec = legacy_scene.build_scene(layout, config, pool, scene_seed(name, seed))
    elif config.shared_repository:
        if name == "urban":
            raise ValueError("the journeys world's repository is rendered in shards: use render_shard(config, shard) "
                             "or selfhelp_env.scenario.build_repository")
        layout = journeys.journey_layout(config, table, seed) if name == "citycentre" else journeys.college_layout(config, table)
        t1 = time.perf_counter()
        pool = texture_pool(name, journeys.texture_seed(config), table.recipes(styled_blocks.layout_styles(layout)),
                            config.texture_share, cache)
        t2 = time.perf_counter()
        scene = scene_seed(name, seed) if name == "citycentre" else scene_seed(name, config.repository_seed)
        spec = styled_blocks.build_scene(layout, config, pool, scene, table)
    else:
        layout = towns.make_layout(name, config, seed, table)
        t1 = time.perf_counter()
        pool = texture_pool(name, seed, table.recipes(styled_blocks.layout_styles(layout)), config.texture_share, cache)
        t2 = time.perf_counter()
        spec = styled_blocks.build_scene(layout, config, pool, scene_seed(name, seed), table)
    if timings is not None:
        timings.update(layout_s=t1 - t0, textures_s=t2 - t1, scene_s=time.perf_counter() - t2)
    return layout, spec


def make_shard_scene(config: WorldConfig, shard: int, timings: dict[str, float] | None = None,
                     cache: Cache | None = None) -> tuple[Any, SceneSpec]:
    """Layout, texture pool and scene spec of repository shard ``shard`` of a journeys world."""
    t0 = time.perf_counter()
    table = style_table(config)
    layout = journeys.shard_layout(config, table, shard)
    t1 = time.perf_counter()
    pool = texture_pool("urban", journeys.texture_seed(config), table.recipes(styled_blocks.layout_styles(layout)),
                        config.texture_share, cache)
    t2 = time.perf_counter()
    spec = styled_blocks.build_scene(layout, config, pool,
                                     int(np.random.default_rng([config.repository_seed, 57, shard]).integers(2**31)), table)
    if timings is not None:
        timings.update(layout_s=t1 - t0, textures_s=t2 - t1, scene_s=time.perf_counter() - t2)
    return layout, spec


def image_labels(layout) -> tuple[np.ndarray, np.ndarray]:
    """``(themes, styles)`` of a layout's images (legacy: the styles are the themes)."""
    names = getattr(layout, "image_theme_names", None)
    if names is None:
        themes = np.array([THEMES[int(t)] for t in layout.image_themes], dtype="<U16")
        return themes, themes
    return np.asarray(names), np.asarray(layout.image_styles)


ARRAY_FIELDS = ("images", "positions", "headings", "ids", "passes", "sections", "themes", "gt_pairs",
                "tolerant_pairs", "styles", "kinds")


@dataclass(frozen=True)
class ImageSet:
    """Images of one world with their camera poses, passes, sections, themes, town styles and
    loop-closure ground truth (see docs/INTERFACES.md).

    ``gt_pairs`` is the strict ground truth, ``tolerant_pairs`` the tolerant one (a superset; see
    :mod:`selfhelp_env.world.groundtruth`); ``styles`` is the town style (family) of the district
    each image is taken in and ``kinds`` its district kind. They default when not given:
    ``tolerant_pairs`` to ``gt_pairs``, ``styles`` to ``themes`` (legacy worlds and image folders)
    and ``kinds`` to ``styles`` (worlds whose styles have no sub-kinds)."""

    name: str
    images: np.ndarray      # (N, H, W, 3) uint8 RGB
    positions: np.ndarray   # (N, 3) float64
    headings: np.ndarray    # (N,) float64 view yaw
    ids: np.ndarray         # (N,) int64
    passes: np.ndarray      # (N,) int64
    sections: np.ndarray    # (N,) int64
    themes: np.ndarray      # (N,) str
    gt_pairs: np.ndarray    # (M, 2) int64, i > j
    tolerant_pairs: np.ndarray | None = field(default=None)  # (M', 2) int64, i > j, a superset of gt_pairs
    styles: np.ndarray | None = field(default=None)          # (N,) str
    kinds: np.ndarray | None = field(default=None)           # (N,) str

    def __post_init__(self) -> None:
        if self.tolerant_pairs is None:
            object.__setattr__(self, "tolerant_pairs", self.gt_pairs)
        if self.styles is None:
            object.__setattr__(self, "styles", np.asarray(self.themes).astype(str))
        if self.kinds is None:
            object.__setattr__(self, "kinds", np.asarray(self.styles).astype(str))

    def __len__(self) -> int:
        return int(self.images.shape[0])

    def __repr__(self) -> str:
        assert self.styles is not None and self.tolerant_pairs is not None  # set by __post_init__
        return (f"ImageSet(name={self.name!r}, n={len(self)}, size={self.images.shape[2]}x{self.images.shape[1]}, "
                f"sections={int(self.sections.max()) + 1 if len(self) else 0}, styles={len(set(self.styles.tolist()))}, "
                f"gt_pairs={len(self.gt_pairs)}, tolerant_pairs={len(self.tolerant_pairs)})")

    def to_arrays(self) -> dict[str, np.ndarray]:
        return {k: getattr(self, k) for k in ARRAY_FIELDS}

    @classmethod
    def from_arrays(cls, name: str, arrays: dict[str, np.ndarray]) -> ImageSet:
        gt = np.asarray(arrays["gt_pairs"], np.int64).reshape(-1, 2)
        themes = np.asarray(arrays["themes"]).astype(str)
        return cls(
            name=name,
            images=np.ascontiguousarray(arrays["images"], np.uint8),
            positions=np.asarray(arrays["positions"], np.float64),
            headings=np.asarray(arrays["headings"], np.float64),
            ids=np.asarray(arrays["ids"], np.int64),
            passes=np.asarray(arrays["passes"], np.int64),
            sections=np.asarray(arrays["sections"], np.int64),
            themes=themes,
            gt_pairs=gt,
            tolerant_pairs=np.asarray(arrays["tolerant_pairs"], np.int64).reshape(-1, 2) if "tolerant_pairs" in arrays else gt,
            styles=np.asarray(arrays["styles"]).astype(str) if "styles" in arrays else themes,
            kinds=np.asarray(arrays["kinds"]).astype(str) if "kinds" in arrays else None,
        )

    @classmethod
    def from_folder(cls, path, poses=None, ground_truth=None, **options: Any) -> ImageSet:
        """The images of a folder on disk (a robot's own images with ``poses.csv``, or an Oxford
        City Centre / New College collection with its ground-truth mask and GPS file): the fields
        :func:`selfhelp_env.world.folder.load_folder` reads (see it for the layouts and ``options``)."""
        return cls(**folder.load_folder(path, poses=poses, ground_truth=ground_truth, **options))


def load_collections(config: Any, repository: str | os.PathLike, route: str | os.PathLike,
                     college: str | os.PathLike[str] | None = None, *, workers: int | None = None, progress: bool = False,
                     route_options: dict[str, Any] | None = None, names: dict[str, str] | None = None,
                     **options: Any) -> dict[str, Any]:
    """The image sets of :meth:`selfhelp_env.scenario.Scenario.from_images` from folders, keyed
    ``repository``, ``route``, ``college`` (``None`` without a ``college`` folder). ``config``: the
    ``WorldConfig`` giving the image size, the ground-truth rule and the route's ``n_sections``; the
    route must have ground truth. ``options`` (of :func:`~selfhelp_env.world.folder.prepare_folder`) apply to every folder,
    ``route_options`` to the route alone (e.g. ``{"cameras": "left"}`` for an interleaved route
    with a plain repository). ``names`` gives the roles' names in messages (e.g. the CLI's
    ``{"college": "--topics-set"}``; default: the role). All three folders are checked before any
    image is decoded; a ready ``ImageSet`` passes through. Two roles given the same folder are
    read as given, with a warning."""
    given = {"repository": repository, "route": route, "college": college}
    names = {role: role for role in given} | dict(names or {})
    per_role = {"route": {"n_sections": config.n_sections, "require_ground_truth": True, **options,
                          **(route_options or {})}}
    plans: dict[str, Any] = {}
    for role, value in given.items():
        if value is None or isinstance(value, ImageSet):
            plans[role] = value
            continue
        name = names[role]
        try:
            plans[role] = folder.prepare_folder(value, config=config, arg=name, **per_role.get(role, options))
        except ValueError as exc:  # name the role in every error
            if str(exc).startswith(f"{name}="):
                raise
            raise ValueError(f"{name}: {exc}") from None
    roots = [(role, p.files.root.resolve()) for role, p in plans.items() if isinstance(p, folder.FolderPlan)]
    for k, (a, root) in enumerate(roots):
        for b, other in roots[k + 1:]:
            if root == other:
                log.warning("%s and %s are the same folder %s: its images play both roles", names[a], names[b], root)
    return {role: ImageSet(**p.load(workers, progress)) if isinstance(p, folder.FolderPlan) else p for role, p in plans.items()}


#: Versions of the journeys world's images: its journeys and college set, and its repository
#: shards; bump the one whose pixels, poses or ground truth change.
JOURNEYS_VERSION = "journeys-4"
SHARD_VERSION = "shards-2"


def world_key(name: str, config: WorldConfig, seed: int) -> str:
    """The cache key of a rendered world (towns and journeys: with the style table's content hash).
    In the journeys world a journey's key holds only the route's settings and the college set's
    only its own (:meth:`WorldConfig.part`); neither depends on the repository's size."""
    table = style_table(config)
    if config.shared_repository:
        role = "route" if name == "citycentre" else "college"
        if name == "urban":
            raise ValueError("the journeys world's repository is sharded: its shards have shard_key(config, shard)")
        return _config.config_key(f"journeys-{role}", JOURNEYS_VERSION, config.part(role), int(seed) if role == "route" else 0,
                                  table.digest)
    return _config.config_key(config, name, int(seed), EARLIER_WORLDS_VERSION, table.digest if table is not None else "legacy")


def shard_key(config: WorldConfig, shard: int) -> str:
    """The cache key of repository shard ``shard`` of a journeys world."""
    if not config.shared_repository:
        raise ValueError(f"layout={config.layout!r} has no repository shards; shards belong to layout='journeys'")
    return _config.config_key("journeys-shard", SHARD_VERSION, config.part("repository"), int(shard),
                              style_table(config).digest)


def _render(name: str, layout, spec, config: WorldConfig, table, progress: bool, stats: dict[str, Any] | None,
            t0: float) -> ImageSet:
    """Compile ``spec`` and render every camera pose of ``layout`` into an :class:`ImageSet`."""
    from selfhelp_env.world.render import CityRenderer, compile_model

    t1 = time.perf_counter()
    model = compile_model(spec)
    t2 = time.perf_counter()
    n = len(layout.positions)
    images = np.empty((n, config.height, config.width, 3), np.uint8)
    iterator: Iterable[int] = range(n)
    if progress:
        iterator = tqdm(iterator, desc=f"render {name}", unit="img")
    with CityRenderer(spec, config, model) as r:
        t3 = time.perf_counter()
        for i in iterator:
            images[i] = r.render(layout.positions[i], float(layout.headings[i]), int(layout.light[i]),
                                 float(layout.light_jitter[i]), occluder=float(layout.occluder[i]),
                                 variant=int(layout.passes[i]))
    t4 = time.perf_counter()
    if stats is not None:
        stats.update(layout_scene_s=t1 - t0, compile_s=t2 - t1, context_s=t3 - t2, render_s=t4 - t3,
                     ngeom=int(model.ngeom), ntex=int(model.ntex), nmat=int(model.nmat), images=n)
    themes, styles = image_labels(layout)
    kinds = None
    if table is not None and table.families:  # district kinds: the styles are their families
        kinds, styles = styles, np.array([table.family(str(k)) for k in styles], dtype=styles.dtype)
    tolerant = pose_pairs(layout.positions, layout.headings, config.gt_tolerance_radius, config.gt_tolerance_deg,
                          config.gt_window) if name == "citycentre" else np.zeros((0, 2), np.int64)
    log.info("world %s: %d images, %d geoms, %d textures, %d materials; scene %.2fs, compile %.2fs, render %.2fs (%.1f fps)",
             name, n, model.ngeom, model.ntex, model.nmat, t1 - t0, t2 - t1, t4 - t3, n / max(t4 - t3, 1e-9))
    return ImageSet(
        name=name, images=images, positions=layout.positions.astype(np.float64), headings=layout.headings.astype(np.float64),
        ids=np.arange(n, dtype=np.int64), passes=layout.passes.astype(np.int64), sections=layout.sections.astype(np.int64),
        themes=themes, gt_pairs=layout.gt_pairs.astype(np.int64), tolerant_pairs=tolerant, styles=styles, kinds=kinds,
    )


def build_world(name: str, config: WorldConfig, seed: int, progress: bool = False,
                stats: dict[str, Any] | None = None, cache: Cache | None = None) -> ImageSet:
    """Lay out, compile and render world ``name`` (the images are not cached; its textures are
    stored in ``cache`` if given). ``stats`` receives timings."""
    from selfhelp_env.world.render import check_gl_process

    check_gl_process()  # fail fast in a forked child, before any work
    t0 = time.perf_counter()
    layout, spec = make_world_scene(name, config, seed, cache=cache)
    return _render(name, layout, spec, config, style_table(config), progress, stats, t0)


def build_shard(config: WorldConfig, shard: int, progress: bool = False, stats: dict[str, Any] | None = None,
                cache: Cache | None = None) -> ImageSet:
    """Lay out, compile and render repository shard ``shard`` of a journeys world (the images are
    not cached; its textures are stored in ``cache`` if given)."""
    from selfhelp_env.world.render import check_gl_process

    check_gl_process()
    t0 = time.perf_counter()
    layout, spec = make_shard_scene(config, shard, cache=cache)
    return _render("urban", layout, spec, config, style_table(config), progress, stats, t0)


def _check_config(config: Any) -> WorldConfig:
    if not isinstance(config, WorldConfig):
        raise ValueError(f"config={config!r} must be a WorldConfig (e.g. WorldConfig.from_preset('tiny'))")
    return config


def render_world(name: str, config: WorldConfig, seed: int, cache: Cache | str | os.PathLike[str] | None = None, progress: bool = False) -> ImageSet:
    """The images of world ``name`` (``urban``, ``college`` or ``citycentre``) for ``config`` and
    ``seed``, from the cache if present (``cache``: a :class:`Cache`, a directory or ``None`` for
    the default cache directory; ``Cache(enabled=False)`` always renders). The journeys world's
    repository is sharded: see :func:`render_shard`."""
    check_world(name)
    _check_config(config)
    seed = _config.check_int("seed", seed, 0, 2**32 - 1)
    store = as_cache(cache)
    key = world_key(name, config, seed)

    def build():
        s = build_world(name, config, seed, progress=progress, cache=store)
        return s.to_arrays(), {"name": name, "seed": seed, "version": WORLD_VERSION}

    arrays, _ = store.get_or_build("world", key, build)
    return ImageSet.from_arrays(name, arrays)


def render_shard(config: WorldConfig, shard: int, cache: Cache | str | os.PathLike[str] | None = None, progress: bool = False,
                 mmap: bool = False) -> ImageSet:
    """The images of repository shard ``shard`` of a journeys world, from the cache if present
    (``mmap``: stored as ``.npy`` files and loaded memory-mapped)."""
    _check_config(config)
    shard = _config.check_int("shard", shard, 0, len(journeys.shard_sizes(config)) - 1)
    store = as_cache(cache)

    def build():
        s = build_shard(config, shard, progress=progress, cache=store)
        return s.to_arrays(), {"name": "urban", "shard": shard, "version": SHARD_VERSION}

    arrays, _ = store.get_or_build("world", shard_key(config, shard), build, mmap=mmap)
    return ImageSet.from_arrays("urban", arrays)
