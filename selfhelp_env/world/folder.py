"""Image collections from disk: a robot's own images, or the Oxford City Centre / New College
datasets (Cummins & Newman, FAB-MAP, IJRR 2008), read into the fields of an
:class:`~selfhelp_env.world.ImageSet` (``ImageSet.from_folder`` makes the ImageSet).

Two folder layouts are read (see docs/REAL_IMAGES.md):

* **Oxford layout** (City Centre, New College)::

      CityCentre/
        Images/0001.jpg 0002.jpg ...      # numbered in order of collection (left, right, left, ...)
        CityCentreGroundTruth.mat         # N x N binary mask (or .txt / .csv); the one file named *GroundTruth*
        ImageCollectionCoordinates.txt    # one (x, y) per image (or .csv / .mat); the one file named *Coordinates* or *GPS*

* **Our layout**: a folder of images plus ``poses.csv`` with a header ``file,x,y,yaw`` (``yaw`` in
  radians, the view direction; or a column ``yaw_deg`` in degrees), one row per image file.

Images are the ``.jpg``/``.jpeg``/``.png`` files of the folder (or, if it has none, of its one
sub-folder that has images; hidden files are skipped), in natural name order (``img9`` before
``img10``), decoded with OpenCV in a thread pool and converted to RGB uint8 of the pipeline's
``size`` = (width, height) (default: the ``config``'s, 320 x 240 for ``small``/``paper``).
``aspect="crop"`` (default) centre-crops each image to the target aspect ratio before resizing, so
nothing is stretched; ``"stretch"`` resizes directly. City Centre's 640 x 480 images have the
target aspect already, so both agree there.

Ground truth (pairs ``(i, j)``, ``i > j``):

* from a **mask**: ``mask[i, j] == 1`` (or ``mask[j, i] == 1``) and ``i - j > gt_window``
  (default 0: the mask is the authority). A mask with values other than 0 and 1 is refused. A
  triangular mask (one triangle filled) is read as symmetric; a mask whose two
  triangles disagree is symmetrised by their union with a warning (``asymmetric="union"``) or
  refused (``asymmetric="refuse"``). The Oxford mask already marks where two images *may* show
  the same place ("correspondences in a zero region are false positives"), so the tolerant
  ground truth is the mask itself; ``tolerant_dilation=k`` widens it by ``k`` frames each way.
* from **poses**: the simulator's rule (``selfhelp_env.world.groundtruth.GroundTruthRule``): strict
  pairs within ``gt_radius`` metres and ``gt_heading_deg`` of view direction, tolerant pairs
  within ``gt_tolerance_radius`` and ``gt_tolerance_deg``, both more than ``gt_window`` frames
  apart; defaults from ``config`` (a :class:`~selfhelp_env.world.WorldConfig`).

Left/right interleaving (``cameras``): ``"both"`` keeps every image; ``"left"``/``"right"`` keep one
camera (``first_camera`` says which the first file is); ``"pair"`` concatenates each left/right
pair side by side into one image of size (2 x width, height). The mask (given for the files or
for the kept images), coordinates and poses are mapped the same way (a pair takes the position
and heading of its first image; the pair mask is 1 where any of its four entries is 1).

Route sections: ``n_sections`` equal sections in order, like the simulator's route; fewer than
``min_section_images`` images per section is an error.

A mask, when present, gives the ground truth even if there are poses (a warning says so); poses,
when present, give positions and headings even if there is a coordinates file. A route
(``require_ground_truth``) with no ground-truth pair is refused, naming the file and the rule, and
one with few pairs is warned about (:func:`~selfhelp_env.world.groundtruth.check_loop_closures`). :func:`selfhelp_env.world.imageset.load_collections` reads the
repository, route and optional college folders of one scenario (the CLI's and the environment's
way in).

Every bad input raises ``ValueError`` naming the file, the value and what is allowed: every file
and table is checked before any image is decoded (:func:`prepare_folder`), and a corrupt image is
reported once all are decoded; nothing is written anywhere. The remaining fields are filled as follows:
``themes``/``styles`` "unknown", ``passes`` 0, positions from the coordinates or poses (z = 0)
or zeros, headings from the poses' yaw or 0.
"""

from __future__ import annotations

import csv
import logging
import math
import os
import re
import warnings
from collections.abc import Iterable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import scipy.io
import scipy.sparse
from tqdm.auto import tqdm

from selfhelp_env import _config
from selfhelp_env.world.config import WorldConfig
from selfhelp_env.world.groundtruth import GroundTruthRule, check_loop_closures

log = logging.getLogger(__name__)

IMAGE_EXTENSIONS = (".jpg", ".jpeg", ".png")
TABLE_EXTENSIONS = (".mat", ".txt", ".csv")
CAMERAS = ("both", "left", "right", "pair")
ASPECTS = ("crop", "stretch")
ASYMMETRIC = ("union", "refuse")
POSES_FILE = "poses.csv"
GROUND_TRUTH_TAGS = ("groundtruth",)
COORDINATE_TAGS = ("coordinates", "gps")

__all__ = ["CAMERAS", "FolderFiles", "FolderPlan", "IMAGE_EXTENSIONS", "find_files", "load_folder",
           "prepare_folder", "read_mask",
           "read_coordinates", "read_poses", "mask_pairs", "natural_key"]


# ----------------------------------------------------------------------------------------------
# finding files


def natural_key(name: str) -> tuple:
    """Sort key putting ``img9`` before ``img10`` (digit runs compare as numbers)."""
    return tuple((0, int(t), "") if t.isdigit() else (1, 0, t.lower()) for t in re.split(r"(\d+)", name) if t)


@dataclass(frozen=True)
class FolderFiles:
    """The files of one collection: images in order, and the optional mask, coordinates, poses."""

    root: Path
    images: tuple[Path, ...]
    mask: Path | None = None
    coordinates: Path | None = None
    poses: Path | None = None


def _image_files(folder: Path) -> list[Path]:
    """The image files of ``folder`` in natural order; a broken symbolic link among them is an error."""
    files = [p for p in folder.iterdir()  # hidden files (e.g. macOS "._0001.jpg" forks in zips) are not images
             if p.suffix.lower() in IMAGE_EXTENSIONS and not p.name.startswith(".")]
    broken = [p for p in files if p.is_symlink() and not p.exists()]
    if broken:
        more = f" ({len(broken) - 1} more like it)" if len(broken) > 1 else ""
        raise ValueError(f"{broken[0]}: a broken symbolic link (to {os.readlink(broken[0])!r}){more}; allowed: "
                         f"readable {'/'.join(IMAGE_EXTENSIONS)} files (restore the target or remove the link)")
    return sorted((p for p in files if p.is_file()), key=lambda p: natural_key(p.name))


def _tagged(root: Path, tags: tuple[str, ...], what: str, arg: str, read) -> Path | None:
    """The one table file of ``root`` whose name holds a tag. The same table in several formats
    (``.mat`` and text, as the Oxford pages publish them) is read from one (the ``.mat``) when
    ``read`` gives the same numbers for each; tables that disagree are refused, naming both."""
    found = sorted((p for p in root.iterdir() if p.is_file() and p.suffix.lower() in TABLE_EXTENSIONS
                    and any(t in p.name.lower() for t in tags)), key=lambda p: (p.suffix.lower() != ".mat", p.name))
    if len(found) <= 1:
        return found[0] if found else None
    first = read(found[0])
    for other in found[1:]:
        table = read(other)
        if table.shape != first.shape and table.T.shape == first.shape:
            table = table.T
        if table.shape != first.shape or not np.allclose(table, first, rtol=1e-5, atol=1e-9, equal_nan=True):
            raise ValueError(f"{root}: the {what} files {found[0].name} {first.shape} and {other.name} {table.shape} "
                             f"disagree; allowed: one {what} file, or files that hold the same table (from Python: "
                             f"name the one to use with {arg}=)")
    log.info("%s: %s read from %s (%s hold the same table)", root, what, found[0].name,
             ", ".join(p.name for p in found[1:]))
    return found[0]


def _path_arg(arg: str, value: Any, what: str) -> Path:
    if not isinstance(value, (str, os.PathLike)):
        raise ValueError(f"{arg}={value!r} must be a {what} path (str or os.PathLike), not {type(value).__name__}")
    return Path(os.fspath(value)).expanduser()


def _existing(arg: str, value: Any) -> Path:
    path = _path_arg(arg, value, "file")
    if not path.is_file():
        raise ValueError(f"{arg}={str(value)!r} is not a file; allowed: an existing file")
    return path


def find_files(path: str | os.PathLike, images: str | os.PathLike[str] | None = None, ground_truth: Any = None,
               coordinates: Any = None, poses: Any = None, arg: str = "path") -> FolderFiles:
    """Locate the images, ground-truth mask, coordinates and poses of collection folder ``path``
    (see the module docstring); explicit arguments override what is found. ``arg`` names ``path``
    in errors."""
    if path is None or str(path) == "":
        raise ValueError(f"{arg}={path!r} must be a folder of images")
    root = _path_arg(arg, path, "folder")
    if not root.is_dir():
        raise ValueError(f"{arg}={str(path)!r} is not a folder (missing or a file); allowed: a folder of "
                         f"{'/'.join(IMAGE_EXTENSIONS)} images")
    if images is not None:
        img_dir = _path_arg("images", images, "folder")
        if not img_dir.is_absolute() and not img_dir.is_dir():
            img_dir = root / img_dir
        if not img_dir.is_dir():
            raise ValueError(f"images={str(images)!r} is not a folder")
        files = _image_files(img_dir)
    else:
        files = _image_files(root)
        if not files:
            subs = [d for d in sorted(root.iterdir()) if d.is_dir() and _image_files(d)]
            if len(subs) > 1:
                raise ValueError(f"{root}: no images at the top and several sub-folders with images "
                                 f"({', '.join(d.name for d in subs)}); allowed: images at the top or in one "
                                 f"sub-folder (from Python: name it with images=)")
            img_dir, files = (subs[0], _image_files(subs[0])) if subs else (root, [])
        else:
            img_dir = root
    if not files:
        raise ValueError(f"{img_dir}: no images found; allowed: {', '.join(IMAGE_EXTENSIONS)} files "
                         f"(in the folder or in its one sub-folder of images)")
    mask = None if isinstance(ground_truth, np.ndarray) else (
        _existing("ground_truth", ground_truth) if ground_truth is not None
        else _tagged(root, GROUND_TRUTH_TAGS, "GroundTruth", "ground_truth", read_mask))
    coords = (_existing("coordinates", coordinates) if coordinates is not None
              else _tagged(root, COORDINATE_TAGS, "Coordinates/GPS", "coordinates",
                           lambda p: _read_table(p, "coordinates")))
    pose_file: Path | None
    if poses is not None:
        pose_file = _existing("poses", poses)
    else:
        pose_file = next((p for p in (root / POSES_FILE, img_dir / POSES_FILE) if p.is_file()), None)
    return FolderFiles(root=root, images=tuple(files), mask=mask, coordinates=coords, poses=pose_file)


# ----------------------------------------------------------------------------------------------
# reading tables


def _mat_array(path: Path, what: str) -> np.ndarray:
    try:
        data = scipy.io.loadmat(str(path))
    except NotImplementedError:
        raise ValueError(f"{path}: a MATLAB v7.3 (HDF5) file, which scipy.io.loadmat cannot read; allowed: "
                         f"re-save it with save(..., '-v7') or as text") from None
    except Exception as e:  # scipy raises several types for a damaged file
        raise ValueError(f"{path}: not a readable .mat file ({e})") from None
    arrays = {}
    for k, v in data.items():
        if k.startswith("__"):
            continue
        if scipy.sparse.issparse(v):
            v = v.toarray()  # type: ignore[attr-defined]  # scipy-stubs' issparse narrows to SparseABC
        if isinstance(v, np.ndarray) and v.ndim == 2 and v.size > 1 and (v.dtype.kind in "biuf"):
            arrays[k] = v
    if len(arrays) != 1:
        names = ", ".join(f"{k} {v.shape}" for k, v in arrays.items()) or "none"
        raise ValueError(f"{path}: the {what} must be the one 2-D numeric variable of the .mat file; found {names}")
    return next(iter(arrays.values()))


def _text_table(path: Path, what: str) -> np.ndarray:
    with open(path, encoding="utf-8-sig", errors="replace") as f:  # (a byte-order mark is not a header)
        lines = [ln.strip() for ln in f]
    lines = [ln for ln in lines if ln and not ln.startswith(("#", "%"))]
    if not lines:
        raise ValueError(f"{path}: the {what} file is empty")
    sep = "," if "," in lines[0] else None

    def row(ln: str) -> list[str]:
        return [t.strip() for t in ln.split(sep)] if sep else ln.split()

    try:
        [float(t) for t in row(lines[0])]
    except ValueError:
        lines = lines[1:]  # a header line
    if not lines:
        raise ValueError(f"{path}: the {what} file has a header but no rows")
    try:
        table = np.loadtxt(lines, delimiter=sep, ndmin=2, dtype=np.float64)
    except ValueError as e:
        raise ValueError(f"{path}: the {what} is not a table of numbers ({e}); allowed: whitespace- or "
                         f"comma-separated numbers, one row per line") from None
    return table


def _read_table(path: Path, what: str) -> np.ndarray:
    if path.suffix.lower() == ".mat":
        return np.asarray(_mat_array(path, what), dtype=np.float64)
    if path.suffix.lower() in (".txt", ".csv"):
        return _text_table(path, what)
    raise ValueError(f"{path}: the {what} must be a {', '.join(TABLE_EXTENSIONS)} file")


def read_mask(path: str | os.PathLike) -> np.ndarray:
    """The ground-truth mask of file ``path`` (.mat, .txt, .csv) as a square float array."""
    path = Path(path)
    mask = _read_table(path, "ground-truth mask")
    if mask.ndim != 2 or mask.shape[0] != mask.shape[1]:
        raise ValueError(f"{path}: the ground-truth mask is {mask.shape[0]} x {mask.shape[1]}, not square; "
                         f"allowed: an N x N matrix, N = the number of images")
    return mask


def read_coordinates(path: str | os.PathLike, columns: tuple[int, int] | None = None) -> np.ndarray:
    """(N, 2) image coordinates of file ``path``: two columns (x, y), three whose first is the image
    number (1..N or 0..N-1), or the two ``columns`` named; a 2 x N table is transposed."""
    path = Path(path)
    table = _read_table(path, "coordinates")
    if table.shape[0] == 2 and table.shape[1] > 3:
        table = table.T
    if columns is not None:
        if len(columns) != 2 or max(columns) >= table.shape[1] or min(columns) < 0:
            raise ValueError(f"coordinate_columns={columns!r} is not two columns of {path} ({table.shape[1]} columns)")
        xy = table[:, list(columns)]
    elif table.shape[1] == 2:
        xy = table
    elif table.shape[1] == 3 and (np.array_equal(table[:, 0], np.arange(len(table)))
                                  or np.array_equal(table[:, 0], np.arange(1, len(table) + 1))):
        xy = table[:, 1:]
    else:
        raise ValueError(f"{path}: the coordinates have {table.shape[1]} columns; allowed: x y, or index x y "
                         f"(from Python: name two with coordinate_columns=(i, j))")
    bad = ~np.isfinite(xy).all(axis=1)
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        x, y = (v.item() for v in xy[k])
        raise ValueError(f"{path}: coordinates of image {k} (row {k + 1}) are ({x!r}, {y!r}), not finite "
                         f"({int(bad.sum())} rows like it); allowed: finite numbers for every image")
    return np.ascontiguousarray(xy, np.float64)


def read_poses(path: str | os.PathLike) -> dict[str, tuple[float, float, float]]:
    """``{file name: (x, y, yaw radians)}`` of a ``poses.csv`` (header ``file,x,y,yaw`` or ``yaw_deg``)."""
    path = Path(path)
    with open(path, newline="", encoding="utf-8-sig") as f:  # (spreadsheets save a byte-order mark)
        rows = list(csv.reader(f))
    rows = [r for r in rows if any(c.strip() for c in r)]
    if not rows:
        raise ValueError(f"{path}: empty; allowed: a header file,x,y,yaw and one row per image")
    header = [c.strip().lower() for c in rows[0]]
    yaw_col = "yaw" if "yaw" in header else "yaw_deg" if "yaw_deg" in header else None
    if not {"file", "x", "y"} <= set(header) or yaw_col is None:
        raise ValueError(f"{path}: header {rows[0]!r}; allowed: columns file, x, y and yaw (radians) or yaw_deg")
    col = {c: header.index(c) for c in ("file", "x", "y", yaw_col)}
    out: dict[str, tuple[float, float, float]] = {}
    for n, r in enumerate(rows[1:], start=2):
        if len(r) != len(header):
            raise ValueError(f"{path}, line {n}: {len(r)} fields, the header has {len(header)}")
        name = r[col["file"]].strip()
        try:
            x, y, yaw = (float(r[col[c]]) for c in ("x", "y", yaw_col))
        except ValueError:
            raise ValueError(f"{path}, line {n}: {r!r} has a value that is not a number in x, y, {yaw_col}") from None
        if not all(map(math.isfinite, (x, y, yaw))):
            raise ValueError(f"{path}, line {n}: pose ({x}, {y}, {yaw}) of {name!r} is not finite; allowed: finite numbers")
        if name in out:
            raise ValueError(f"{path}, line {n}: image {name!r} appears twice; allowed: one row per image")
        out[name] = (x, y, math.radians(yaw) if yaw_col == "yaw_deg" else yaw)
    return out


# ----------------------------------------------------------------------------------------------
# ground truth


def _binary(m: np.ndarray, source: str) -> np.ndarray:
    """``m == 1`` after checking that every entry is 0 or 1."""
    if m.dtype == bool:
        return m
    with np.errstate(invalid="ignore"):
        bad = ~((m == 0) | (m == 1))
    if bad.any():
        i, j = (int(v) for v in np.argwhere(bad)[0])
        raise ValueError(f"{source}: the ground-truth mask has value {m[i, j].item()!r} at ({i}, {j}) "
                         f"({int(bad.sum())} entries not 0 or 1); allowed: 0 and 1 only")
    return m == 1


def mask_pairs(mask: np.ndarray, window: int = 0, asymmetric: str = "union", source: str = "mask") -> np.ndarray:
    """Pairs ``(i, j)``, ``i > j + window``, where the binary ``mask`` is 1 (either triangle; see the
    module docstring for asymmetric masks). ``source`` names the mask in errors and warnings."""
    _config.check_choice("asymmetric", asymmetric, ASYMMETRIC)
    m = np.asarray(mask)
    if m.ndim != 2 or m.shape[0] != m.shape[1]:
        raise ValueError(f"{source}: the ground-truth mask has shape {m.shape}, not square; allowed: N x N")
    m = _binary(m, source)
    lower, upper = np.tril(m, -1), np.triu(m, 1).T
    if lower.any() and upper.any() and not np.array_equal(lower, upper):
        differ = int((lower != upper).sum())
        if asymmetric == "refuse":
            raise ValueError(f"{source}: the ground-truth mask is not symmetric ({differ} pairs set in one triangle "
                             f"only); allowed: a symmetric or triangular mask, or asymmetric='union'")
        msg = f"{source}: the ground-truth mask is not symmetric ({differ} pairs set in one triangle only); using their union"
        log.warning(msg)
        warnings.warn(msg, stacklevel=2)
    i, j = np.nonzero(lower | upper)
    keep = (i - j) > int(window)
    out = np.stack([i[keep], j[keep]], 1).astype(np.int64)
    return out[np.lexsort((out[:, 1], out[:, 0]))] if len(out) else np.zeros((0, 2), np.int64)


def dilate_pairs(pairs: np.ndarray, n: int, frames: int, window: int = 0) -> np.ndarray:
    """``pairs`` widened by up to ``frames`` frames on either image (kept ``i > j + window``, in range)."""
    pairs = np.asarray(pairs, np.int64).reshape(-1, 2)
    if frames == 0 or len(pairs) == 0:
        return pairs
    d = np.arange(-frames, frames + 1)
    di, dj = (a.ravel() for a in np.meshgrid(d, d, indexing="ij"))
    i = (pairs[:, :1] + di).ravel()
    j = (pairs[:, 1:] + dj).ravel()
    keep = (j >= 0) & (i < n) & (i - j > window)
    return np.unique(np.stack([i[keep], j[keep]], 1), axis=0)


# ----------------------------------------------------------------------------------------------
# images


def _decode(path: Path, size: tuple[int, int], aspect: str) -> np.ndarray | str:
    """RGB uint8 image of ``size`` (width, height) from file ``path``, or an error text."""
    import cv2  # OpenCV: a heavy import, paid when images are decoded

    try:
        data = np.fromfile(str(path), np.uint8)
    except OSError as e:
        return f"cannot be read ({e.strerror or e})"
    if data.size == 0:
        return "is empty (0 bytes)"
    img = cv2.imdecode(data, cv2.IMREAD_COLOR)
    if img is None or img.size == 0:
        return "is not a decodable JPEG/PNG image (corrupt or another format)"
    w, h = size
    if aspect == "crop":
        ih, iw = img.shape[:2]
        if iw * h > ih * w:      # too wide: crop the sides
            cw = max(1, round(ih * w / h))
            x0 = (iw - cw) // 2
            img = img[:, x0:x0 + cw]
        elif iw * h < ih * w:    # too tall: crop top and bottom
            ch = max(1, round(iw * h / w))
            y0 = (ih - ch) // 2
            img = img[y0:y0 + ch]
    ih, iw = img.shape[:2]
    interp = cv2.INTER_AREA if iw >= w and ih >= h else cv2.INTER_LINEAR
    if (iw, ih) != (w, h):
        img = cv2.resize(img, (w, h), interpolation=interp)
    return cv2.cvtColor(img, cv2.COLOR_BGR2RGB)


def decode_images(files: tuple[Path, ...] | list[Path], size: tuple[int, int], aspect: str = "crop",
                  workers: int | None = None, progress: bool = False) -> np.ndarray:
    """(N, H, W, 3) uint8 RGB images of ``files``, decoded by OpenCV in ``workers`` threads."""
    w, h = size
    out = np.empty((len(files), h, w, 3), np.uint8)
    workers = workers or min(4, os.cpu_count() or 1)
    errors: list[tuple[Path, str]] = []
    with ThreadPoolExecutor(max_workers=workers) as pool:
        results: Iterable[Any] = pool.map(lambda p: _decode(p, size, aspect), files)
        if progress:
            results = tqdm(results, total=len(files), desc="decode images", unit="img")
        for k, r in enumerate(results):
            if isinstance(r, str):
                errors.append((files[k], r))
            else:
                out[k] = r
    if errors:
        path, why = errors[0]
        more = f" ({len(errors) - 1} more files like it)" if len(errors) > 1 else ""
        raise ValueError(f"{path}: image {why}{more}; allowed: readable {'/'.join(IMAGE_EXTENSIONS)} files")
    return out


# ----------------------------------------------------------------------------------------------
# the collection


def _select(n_files: int, cameras: str, first_camera: str, root: Path) -> np.ndarray:
    """Indices of the kept files (``both``/``left``/``right``) or of each pair's first file (``pair``)."""
    first = 0 if first_camera == "left" else 1
    if cameras == "both":
        return np.arange(n_files)
    if cameras == "pair":
        if n_files % 2:
            raise ValueError(f"{root}: cameras='pair' needs an even number of images, found {n_files}")
        return np.arange(0, n_files, 2)
    start = first if cameras == "left" else 1 - first
    return np.arange(start, n_files, 2)


def _map_mask(mask: np.ndarray, n_files: int, keep: np.ndarray, cameras: str, source: str) -> np.ndarray:
    """The mask of the kept images from a mask of the files (or of the kept images already)."""
    n = len(mask)
    if cameras == "both" or (n == len(keep) and n != n_files):
        if n != len(keep):
            raise ValueError(f"{source}: the ground-truth mask is {n} x {n} but there are {len(keep)} images; "
                             f"allowed: {len(keep)} x {len(keep)}")
        return mask
    if n != n_files:
        raise ValueError(f"{source}: the ground-truth mask is {n} x {n} but there are {n_files} image files "
                         f"({len(keep)} with cameras={cameras!r}); allowed: {n_files} x {n_files} or {len(keep)} x {len(keep)}")
    if cameras == "pair":
        return np.asarray(_binary(mask, source).reshape(n // 2, 2, n // 2, 2).any(axis=(1, 3)))
    return mask[np.ix_(keep, keep)]


def _check_size(size: Any) -> tuple[int, int]:
    try:
        w, h = size
    except (TypeError, ValueError):
        raise ValueError(f"size={size!r} must be (width, height)") from None
    return _config.check_int("size width", w, 32, 4096), _config.check_int("size height", h, 24, 4096)


@dataclass(frozen=True)
class FolderPlan:
    """A checked collection, everything but its pixels: :meth:`load` decodes the images."""

    files: FolderFiles
    decode: tuple[Path, ...]      # the files to decode, in order
    size: tuple[int, int]
    aspect: str
    pair_order: tuple[int, int] | None   # cameras="pair": (left, right) offsets within each decoded pair
    fields: dict                  # every other ImageSet field

    def __len__(self) -> int:
        return len(self.fields["ids"])

    def load(self, workers: int | None = None, progress: bool = False) -> dict[str, Any]:
        """Decode the images (``workers`` threads, a progress bar if ``progress``): the keyword
        arguments of an :class:`~selfhelp_env.world.ImageSet` (``images`` and :attr:`fields`)."""
        if workers is not None:
            workers = _config.check_int("workers", workers, 1, 256)
        imgs = decode_images(self.decode, self.size, self.aspect, workers, progress)
        if self.pair_order is not None:
            a, b = self.pair_order
            imgs = np.concatenate([imgs[a::2], imgs[b::2]], axis=2)
        f = self.fields
        log.info("folder %s: %d images of %dx%d, %d ground-truth pairs (%d tolerant), %d sections", self.files.root,
                 len(imgs), imgs.shape[2], imgs.shape[1], len(f["gt_pairs"]), len(f["tolerant_pairs"]),
                 int(f["sections"].max()) + 1)
        return {"images": imgs, **f}


def load_folder(path: str | os.PathLike, poses: Any = None, ground_truth: Any = None, *, workers: int | None = None,
                progress: bool = False, **options: Any) -> dict[str, Any]:
    """The :class:`~selfhelp_env.world.ImageSet` fields of collection folder ``path`` (see the
    module docstring; ``options`` are those of :func:`prepare_folder`): every file and table is
    checked before any image is decoded (``workers`` threads, a progress bar if ``progress``).
    ``ImageSet.from_folder`` makes the ImageSet."""
    return prepare_folder(path, poses, ground_truth, **options).load(workers, progress)


def prepare_folder(path: str | os.PathLike, poses: Any = None, ground_truth: Any = None, *,
                   coordinates: Any = None, images: Any = None, name: str | None = None, config: Any = None,
                   size: tuple[int, int] | None = None, aspect: str = "crop", cameras: str = "both",
                   first_camera: str = "left", n_sections: int = 1, min_section_images: int = 2,
                   require_ground_truth: bool = False, gt_window: int | None = None, gt_radius: float | None = None,
                   gt_heading_deg: float | None = None, gt_tolerance_radius: float | None = None,
                   gt_tolerance_deg: float | None = None, tolerant_dilation: int = 0, asymmetric: str = "union",
                   coordinate_columns: tuple[int, int] | None = None, arg: str = "path") -> FolderPlan:
    """Find and check everything of collection folder ``path`` except its pixels (module docstring).

    ``poses``, ``ground_truth`` (a file, or an N x N array), ``coordinates``, ``images`` (a folder)
    override what :func:`find_files` finds. ``config``: a ``WorldConfig`` whose ``width``/``height``
    give ``size`` and whose ground-truth fields give the pose rule
    (:meth:`GroundTruthRule.from_world_config`; ``size`` and the ``gt_*`` arguments override them;
    a mask's window is 0 unless ``gt_window`` is given). ``require_ground_truth``: a route needs a
    mask or poses. ``arg`` names ``path`` in errors.
    """
    # -- arguments (before touching any file) --
    if config is None:
        config = WorldConfig()
    elif not isinstance(config, WorldConfig):
        raise ValueError(f"config={config!r} must be a WorldConfig or None")
    size = _check_size(size if size is not None else (config.width, config.height))
    _config.check_choice("aspect", aspect, ASPECTS)
    _config.check_choice("cameras", cameras, CAMERAS)
    _config.check_choice("first_camera", first_camera, ("left", "right"))
    n_sections = _config.check_int("n_sections", n_sections, 1, 100_000)
    min_section_images = _config.check_int("min_section_images", min_section_images, 1, 100_000)
    tolerant_dilation = _config.check_int("tolerant_dilation", tolerant_dilation, 0, 1000)
    _config.check_choice("asymmetric", asymmetric, ASYMMETRIC)
    rule = GroundTruthRule.from_world_config(config, radius=gt_radius, heading_deg=gt_heading_deg, window=gt_window,
                                             tolerance_radius=gt_tolerance_radius, tolerance_deg=gt_tolerance_deg)

    # -- files and tables (cheap; every check before decoding) --
    files = find_files(path, images=images, ground_truth=ground_truth, coordinates=coordinates, poses=poses, arg=arg)
    n_files = len(files.images)
    keep = _select(n_files, cameras, first_camera, files.root)
    n = len(keep)
    positions, headings = _poses(files, keep, cameras, coordinate_columns)
    found = _mask(files, ground_truth, keep, cameras)
    if found is not None:
        mask, source = found
        window = 0 if gt_window is None else rule.window  # a mask is the authority unless gt_window is given
        strict = mask_pairs(mask, window, asymmetric, source)
        tolerant = dilate_pairs(strict, n, tolerant_dilation, window)
        how = f"the mask's entries equal to 1, more than gt_window={window} images apart"
        if files.poses is not None:
            log.warning("%s: both the mask %s and %s: the ground truth comes from the mask; %s gives the positions "
                        "and headings only", files.root, source, files.poses.name, files.poses.name)
    elif files.poses is not None:
        strict, tolerant = rule.pairs(positions, headings)
        source, how = str(files.poses), rule.describe()
    elif require_ground_truth:
        raise ValueError(f"{files.root}: no ground truth: no file named *GroundTruth* ({', '.join(TABLE_EXTENSIONS)}) "
                         f"and no {POSES_FILE}; allowed: one of them in the folder (from Python: ground_truth= or "
                         f"poses=)")
    else:
        strict = tolerant = np.zeros((0, 2), np.int64)
    if require_ground_truth:  # a route: it must have a loop closure to score
        check_loop_closures(strict, source, how)

    fields = dict(
        name=name or files.root.name, positions=positions, headings=headings, ids=np.arange(n, dtype=np.int64),
        passes=np.zeros(n, np.int64), sections=_sections(n, n_sections, min_section_images, files.root, cameras),
        themes=np.full(n, "unknown"), gt_pairs=strict, tolerant_pairs=tolerant, styles=np.full(n, "unknown"),
    )
    if cameras == "pair":
        return FolderPlan(files, files.images, size, aspect, (0, 1) if first_camera == "left" else (1, 0), fields)
    return FolderPlan(files, tuple(files.images[k] for k in keep), size, aspect, None, fields)


def _poses(files: FolderFiles, keep: np.ndarray, cameras: str,
           coordinate_columns: tuple[int, int] | None) -> tuple[np.ndarray, np.ndarray]:
    """``(positions (n, 3), headings (n,))`` of the kept images: from ``poses.csv`` (x, y, yaw),
    else from the coordinates file (x, y; headings 0), else zeros."""
    n_files, n = len(files.images), len(keep)
    positions = np.zeros((n, 3), np.float64)
    headings = np.zeros(n, np.float64)
    if files.poses is not None:
        table = read_poses(files.poses)
        names = [p.name for p in files.images]
        missing = [nm for nm in names if nm not in table]
        extra = sorted(set(table) - set(names))
        if missing or extra:
            raise ValueError(f"{files.poses}: poses and images differ: {len(missing)} images without a pose "
                             f"{missing[:3]}, {len(extra)} poses without an image {extra[:3]}; allowed: one row per image file")
        xyyaw = np.array([table[names[k]] for k in keep], np.float64).reshape(-1, 3)
        positions[:, :2], headings[:] = xyyaw[:, :2], xyyaw[:, 2]
    elif files.coordinates is not None:
        xy = read_coordinates(files.coordinates, coordinate_columns)
        if len(xy) == n_files:
            xy = xy[keep]
        elif len(xy) != n:
            raise ValueError(f"{files.coordinates}: {len(xy)} coordinates but {n_files} image files "
                             f"({n} kept with cameras={cameras!r}); allowed: one row per image")
        positions[:, :2] = xy
    return positions, headings


def _mask(files: FolderFiles, ground_truth: Any, keep: np.ndarray, cameras: str) -> tuple[np.ndarray, str] | None:
    """``(mask of the kept images, its source for errors)`` from a ``ground_truth`` array or the
    mask file, or ``None`` without either."""
    if isinstance(ground_truth, np.ndarray):
        mask, source = np.asarray(ground_truth), "ground_truth array"
        if mask.ndim != 2 or mask.shape[0] != mask.shape[1]:
            raise ValueError(f"ground_truth: the mask array has shape {mask.shape}, not square; allowed: N x N")
    elif files.mask is not None:
        mask, source = read_mask(files.mask), str(files.mask)
    else:
        return None
    return _map_mask(mask, len(files.images), keep, cameras, source), source


def _sections(n: int, n_sections: int, min_section_images: int, root: Path, cameras: str) -> np.ndarray:
    """``n_sections`` equal sections of ``n`` images in order, each of at least ``min_section_images``."""
    need = min_section_images * n_sections
    if n < need:
        kept = "" if cameras == "both" else f" with cameras={cameras!r}"
        if n_sections == 1:
            raise ValueError(f"{root}: {n} image{'s' if n != 1 else ''}{kept}; allowed: at least {need} images")
        fewer = f" (from Python: n_sections <= {n // min_section_images})" if n >= min_section_images else ""
        raise ValueError(f"{root}: {n} images{kept} in n_sections={n_sections} sections give fewer than "
                         f"{min_section_images} per section; allowed: at least {need} images{fewer}")
    return np.minimum(np.arange(n) * n_sections // n, n_sections - 1).astype(np.int64)
