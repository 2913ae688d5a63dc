"""ROS map_server maps: the YAML and its PGM/PNG image, turned into obstacle polygons.

The conventions are map_server's: image row 0 is the top of the map; ``origin`` is the
pose ``[x, y, yaw]`` of the lower-left pixel, and the map turns about it by ``yaw``. In
``trinary`` and ``scale`` modes a pixel's occupancy is ``(255 - v) / 255`` (``v / 255`` with
``negate: 1``), averaged over colour channels; above ``occupied_thresh`` it is occupied,
below ``free_thresh`` free. Between them a pixel is unknown in ``trinary`` mode and a
probability in ``scale`` mode (where only transparent pixels are unknown). In ``raw`` mode
the value is the occupancy in percent (above 100: unknown). cocarry treats occupied and
unknown cells as obstacles, as a planner must, and everything of the arena outside a
turned image too.
"""

from __future__ import annotations

import math
import stat
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import shapely
from numpy.typing import NDArray
from shapely.geometry import Polygon

from cocarry import yamlfiles
from cocarry.errors import InvalidInputError

_MODES = ("trinary", "scale", "raw")
MAX_IMAGE_BYTES = 200_000_000  # a 14 000 × 14 000 grey image: far beyond any building
MAX_RESOLUTION_M = 10.0  # m per cell
MAX_SIDE_M = 1000.0  # a side of the map (the scenarios' limit on an arena's side)
MAX_PIXELS = 150_000_000  # 12 000 × 12 000 cells fit (below Pillow's own refusal, 179 M)


class MapError(InvalidInputError):
    """A map_server map that cannot be read or does not follow the format."""


@dataclass(frozen=True)
class RosMap:
    """A map_server map: blocked cells (row 0 at the bottom), resolution and origin."""

    blocked: NDArray[np.bool_]
    resolution_m: float
    origin: tuple[float, float, float]

    @property
    def size_m(self) -> tuple[float, float]:
        rows, cols = self.blocked.shape
        return cols * self.resolution_m, rows * self.resolution_m

    def cell_centre(self, row: int, col: int) -> tuple[float, float]:
        """Map-frame centre of the cell ``row`` (from the bottom), ``col``."""
        ox, oy, yaw = self.origin
        u, v = (col + 0.5) * self.resolution_m, (row + 0.5) * self.resolution_m
        c, s = math.cos(yaw), math.sin(yaw)
        return ox + c * u - s * v, oy + s * u + c * v

    def footprint(self) -> Polygon:
        """The image's rectangle in the map frame."""
        w, h = self.size_m
        return self._to_map(shapely.box(0.0, 0.0, w, h))

    def bounds(self) -> tuple[float, float, float, float]:
        return tuple(float(v) for v in self.footprint().bounds)  # type: ignore[return-value]

    def _to_map(self, geom):
        ox, oy, yaw = self.origin
        rotated = shapely.affinity.rotate(geom, yaw, origin=(0.0, 0.0), use_radians=True)
        return shapely.affinity.translate(rotated, ox, oy)

    def polygons(self, limit: int | None = None) -> list[Polygon]:
        """Blocked cells as polygons (runs of cells merged into rectangles), plus what of
        the axis-aligned arena around a turned map lies outside the image. More than
        ``limit`` rectangles is :class:`MapError`, said as soon as they are counted (a
        map of noise would make millions, and take minutes)."""
        r = self.resolution_m
        boxes = []
        rows = self.blocked.shape[0]
        open_runs: dict[tuple[int, int], int] = {}  # (c0, c1) -> first row of the rectangle
        for row in range(rows + 1):
            runs = set()
            if row < rows:
                line = np.concatenate([[False], self.blocked[row], [False]])
                edges = np.flatnonzero(line[1:] != line[:-1])
                runs = {(int(a), int(b)) for a, b in zip(edges[::2], edges[1::2], strict=True)}
            for run in list(open_runs):
                if run not in runs:
                    boxes.append((run[0], open_runs.pop(run), run[1], row))
            if limit is not None and len(boxes) + len(open_runs) > limit:
                raise MapError(
                    f"the map makes more than {limit:,} obstacle rectangles (by row {row} of "
                    f"{rows}): too fine-grained a map to plan on (is it a map of noise?)"
                )
            for run in runs:
                open_runs.setdefault(run, row)
        corners = np.asarray(boxes, dtype=float).reshape(-1, 4) * r  # made at once
        made = shapely.box(corners[:, 0], corners[:, 1], corners[:, 2], corners[:, 3])
        polygons = [self._to_map(b) for b in made]
        if self.origin[2] % (math.pi / 2) != 0.0:
            outside = shapely.box(*self.bounds()).difference(self.footprint())
            polygons += [g for g in getattr(outside, "geoms", [outside]) if g.area > 1e-9]
        return polygons


def _blocked(
    pixels: NDArray[np.float64],
    alpha: NDArray[np.float64] | None,
    mode: str,
    negate: bool,
    occupied: float,
    free: float,
) -> NDArray[np.bool_]:
    """Which grey values (0..255) map_server reads as blocked in ``mode``."""
    if mode == "raw":
        return (pixels > 100.0 * occupied) | (pixels > 100)
    p = pixels / 255.0 if negate else (255.0 - pixels) / 255.0
    if mode == "trinary":
        return (p > occupied) | (p >= free)  # occupied, or unknown (between)
    blocked = p > occupied  # scale: between the thresholds is a probability, not unknown
    if alpha is not None:
        blocked |= alpha == 0  # transparent pixels are unknown
    return blocked


def _check_size(path: Path, size: tuple[int, int], resolution: float) -> None:
    """Refuse, before its image is decoded, a map with more cells than
    :data:`MAX_PIXELS` or a side beyond :data:`MAX_SIDE_M`."""
    cols, rows = size
    if cols * rows > MAX_PIXELS:
        raise MapError(
            f"{path}: image: {cols} × {rows} cells is more than the limit of {MAX_PIXELS:,} "
            f"({cols * resolution:g} × {rows * resolution:g} m at {resolution:g} m a cell)"
        )
    side = max(cols, rows) * resolution
    if side > MAX_SIDE_M:
        raise MapError(
            f"{path}: resolution: {cols} × {rows} cells of {resolution:g} m "
            f"make a side of {side:g} m, beyond the limit of {MAX_SIDE_M:g} m"
        )


def load_ros_map(path: Path) -> RosMap:
    """Read a map_server YAML and its image; every error names the file and the key."""
    from PIL import Image, UnidentifiedImageError

    path = Path(path)
    meta = yamlfiles.load(path, "map_server map YAML", MapError)
    if not isinstance(meta, dict):
        raise MapError(f"{path}: a map_server map YAML must be a mapping")
    for key in ("image", "resolution", "origin"):
        if key not in meta:
            raise MapError(f"{path}: {key}: missing")
    unknown = set(meta) - {
        "image",
        "resolution",
        "origin",
        "negate",
        "occupied_thresh",
        "free_thresh",
        "mode",
    }
    if unknown:
        raise MapError(f"{path}: {sorted(unknown)[0]}: unknown key")
    resolution = meta["resolution"]
    if not (isinstance(resolution, int | float) and math.isfinite(resolution) and resolution > 0):
        raise MapError(f"{path}: resolution: must be a number > 0, got {resolution!r}")
    if resolution > MAX_RESOLUTION_M:
        raise MapError(
            f"{path}: resolution: {resolution:g} m per cell is beyond the limit of "
            f"{MAX_RESOLUTION_M:g} m (a map of rooms has cells of centimetres)"
        )
    origin = meta["origin"]
    if not (
        isinstance(origin, list)
        and len(origin) == 3
        and all(isinstance(v, int | float) and math.isfinite(v) for v in origin)
    ):
        raise MapError(f"{path}: origin: must be [x, y, yaw], got {origin!r}")
    why = yamlfiles.beyond_a_turn("the yaw", origin[2])
    if why:
        raise MapError(f"{path}: origin: {why}")
    occupied = meta.get("occupied_thresh", 0.65)
    free = meta.get("free_thresh", 0.196)
    for key, value in (("occupied_thresh", occupied), ("free_thresh", free)):
        if not (isinstance(value, int | float) and 0.0 <= value <= 1.0):
            raise MapError(f"{path}: {key}: must be a number in [0, 1], got {value!r}")
    if not free < occupied:
        raise MapError(f"{path}: free_thresh ({free}) must be below occupied_thresh ({occupied})")
    negate = meta.get("negate", 0)
    if negate not in (0, 1, True, False):
        raise MapError(f"{path}: negate: must be 0 or 1, got {negate!r}")
    mode = meta.get("mode", "trinary")
    if mode not in _MODES:
        raise MapError(f"{path}: mode: must be one of {', '.join(_MODES)}, got {mode!r}")
    image_path = (path.parent / str(meta["image"])).resolve()
    try:
        if not stat.S_ISREG(image_path.stat().st_mode):  # a FIFO or a device would hang
            raise MapError(f"{path}: image: {image_path} is not a regular file")
        if image_path.stat().st_size > MAX_IMAGE_BYTES:
            raise MapError(f"{path}: image: {image_path} is larger than {MAX_IMAGE_BYTES:,} bytes")
        with warnings.catch_warnings():
            # the image's size is known before it is decoded: the bounds first (Pillow's
            # own "decompression bomb" warning is then ours to give, in metres)
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            im = Image.open(image_path)
        with im:
            _check_size(path, im.size, float(resolution))
            wide = im.mode in ("I;16", "I;16B", "I;16L", "I")  # 16-bit grey: 0..65535
            grey = im.mode == "L"  # 8 bits: the usual map_server image
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", Image.DecompressionBombWarning)
                pixels = np.asarray(
                    im.convert("RGBA") if im.mode in ("P", "RGBA", "LA") else im,
                    dtype=np.uint8 if grey else float,
                )
            if wide:
                pixels = pixels / 257.0  # as map_server reads 16 bits: onto 0..255
    except FileNotFoundError:
        raise MapError(f"{path}: image: no such file {image_path}") from None
    except Image.DecompressionBombError:  # (Pillow refuses it as it opens)
        bound = min(MAX_PIXELS, 2 * (Image.MAX_IMAGE_PIXELS or MAX_PIXELS))
        raise MapError(
            f"{path}: image: {image_path} is too large: more cells than the limit of {bound:,}"
        ) from None
    except (UnidentifiedImageError, OSError, ValueError) as err:
        raise MapError(f"{path}: image: cannot read {image_path}: {err}") from None
    thresholds = (mode, bool(negate), occupied, free)
    if pixels.dtype == np.uint8:  # each of the 256 values decided once, then looked up
        blocked = _blocked(np.arange(256, dtype=float), None, *thresholds)[pixels]
    else:
        alpha = pixels[..., 3] if pixels.ndim == 3 and pixels.shape[2] == 4 else None
        if pixels.ndim == 3:
            pixels = pixels[..., :3].mean(axis=2)
        blocked = _blocked(pixels, alpha, *thresholds)
    # image row 0 is the top of the map: flip so that row 0 is the bottom
    return RosMap(
        np.ascontiguousarray(blocked[::-1]),
        float(resolution),
        (float(origin[0]), float(origin[1]), float(origin[2])),
    )
