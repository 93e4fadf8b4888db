"""Occupancy maps as ROS map_server files: a PGM image and a YAML description beside it.

Conventions are map_server's: image row 0 is the top of the map (the highest y), ``origin`` is the
map-frame pose of the lower-left pixel, and with ``negate: 0`` a pixel's occupancy probability is
``(255 - value) / 255``: above ``occupied_thresh`` occupied, below ``free_thresh`` free, else unknown.
Written maps use map_saver's trinary values: 0 occupied, 254 free, 205 unknown.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from mplog.errors import InputError
from mplog.grid import FREE, OCCUPIED, UNKNOWN, OccupancyGrid
from mplog.io.atomic import write_bytes, write_text

OCCUPIED_THRESH = 0.65
FREE_THRESH = 0.196
_PIXEL = {OCCUPIED: 0, FREE: 254, UNKNOWN: 205}


def save_map(yaml_path: str | Path, grid: OccupancyGrid) -> tuple[Path, Path]:
    """Write ``<name>.pgm`` and ``<name>.yaml`` (atomically); returns both paths."""
    yaml_path = Path(yaml_path)
    pgm_path = yaml_path.with_suffix(".pgm")
    pixels = np.full(grid.data.shape, _PIXEL[UNKNOWN], dtype=np.uint8)
    pixels[(grid.data >= FREE) & (grid.data < FREE_THRESH * OCCUPIED)] = _PIXEL[FREE]
    pixels[grid.data > OCCUPIED_THRESH * OCCUPIED] = _PIXEL[OCCUPIED]
    rows, cols = grid.shape
    header = f"P5\n# mplog occupancy map, {grid.resolution} m/cell\n{cols} {rows}\n255\n".encode()
    write_bytes(pgm_path, header + np.flipud(pixels).tobytes())
    x0, y0 = grid.origin
    write_text(
        yaml_path,
        f"image: {pgm_path.name}\n"
        f"mode: trinary\n"
        f"resolution: {grid.resolution:.6g}\n"
        f"origin: [{x0:.6g}, {y0:.6g}, 0.0]\n"
        f"negate: 0\n"
        f"occupied_thresh: {OCCUPIED_THRESH}\n"
        f"free_thresh: {FREE_THRESH}\n",
    )
    return pgm_path, yaml_path


def _read_pgm(path: Path) -> np.ndarray:
    """The pixels of a binary (P5) or plain (P2) 8-bit PGM, row 0 at the top."""
    data = path.read_bytes()
    fields: list[bytes] = []
    pos = 0
    while len(fields) < 4:
        while pos < len(data) and data[pos : pos + 1].isspace():
            pos += 1
        if data[pos : pos + 1] == b"#":
            pos = data.find(b"\n", pos) + 1 or len(data)
            continue
        end = pos
        while end < len(data) and not data[end : end + 1].isspace():
            end += 1
        if end == pos:
            raise InputError(f"{path}: not a PGM image (header ends early)")
        fields.append(data[pos:end])
        pos = end
    magic, cols, rows, maxval = fields[0], int(fields[1]), int(fields[2]), int(fields[3])
    if magic == b"P5":
        if maxval > 255:
            raise InputError(f"{path}: 16-bit PGM maps are not supported")
        pixels = np.frombuffer(data, dtype=np.uint8, count=rows * cols, offset=pos + 1)
    elif magic == b"P2":
        levels = np.loadtxt(io.BytesIO(data[pos:]), dtype=np.int64).reshape(-1)[: rows * cols]
        pixels = np.round(levels * (255.0 / maxval)).astype(np.uint8)
    else:
        raise InputError(f"{path}: not a PGM image (magic {magic!r})")
    if pixels.size != rows * cols:
        raise InputError(f"{path}: PGM image is truncated")
    return pixels.reshape(rows, cols)


def load_map(yaml_path: str | Path) -> OccupancyGrid:
    """An ``OccupancyGrid`` from a map_server YAML file and the image it names."""
    from ruamel.yaml import YAML, YAMLError

    yaml_path = Path(yaml_path)
    if not yaml_path.is_file():
        raise InputError(f"{yaml_path}: no such map file")
    try:
        doc = YAML(typ="safe").load(yaml_path.read_text())
        image = yaml_path.parent / str(doc["image"])
        resolution = float(doc["resolution"])
        origin = [float(v) for v in doc["origin"]]
        negate = int(doc.get("negate", 0))
        occupied_thresh = float(doc.get("occupied_thresh", OCCUPIED_THRESH))
        free_thresh = float(doc.get("free_thresh", FREE_THRESH))
    except (YAMLError, KeyError, TypeError, ValueError) as exc:
        raise InputError(f"{yaml_path}: not a map_server map description ({exc})") from None
    if len(origin) < 2 or (len(origin) > 2 and abs(origin[2]) > 1e-9):
        raise InputError(f"{yaml_path}: origin must be [x, y, 0]; rotated maps are not supported")
    if not image.is_file():
        raise InputError(f"{yaml_path}: names image {image}, which does not exist")
    if image.suffix.lower() != ".pgm":
        raise InputError(f"{yaml_path}: only PGM map images are supported, not {image.name}")
    pixels = np.flipud(_read_pgm(image)).astype(float)
    p = pixels / 255.0 if negate else (255.0 - pixels) / 255.0
    data = np.full(pixels.shape, UNKNOWN, dtype=np.int8)
    data[p > occupied_thresh] = OCCUPIED
    data[p < free_thresh] = FREE
    return OccupancyGrid(data, resolution, (origin[0], origin[1]))
