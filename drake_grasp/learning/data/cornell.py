"""The Cornell grasp dataset format: reading and writing its folders, the paper's RG-D preprocessing, augmentation and
the image-wise and object-wise splits (grasp-rectangle paper sec. V-A).

Per image ``pcdXXXX`` a folder holds ``pcdXXXXr.png`` (colour, 640x480), ``pcdXXXXcpos.txt`` and optionally
``pcdXXXXcneg.txt`` (good and bad grasp rectangles, four "x y" corner lines each, in Cornell's corner order: see
:mod:`drake_grasp.perception.rectangles`), ``pcdXXXX.txt`` (the PCD v0.7 ASCII point cloud, fields x y z rgb index, in
millimetres) and optionally ``pcdXXXXd.tiff`` (float32 depth in metres, as the reference tools save it). Files are
found by name anywhere below the folder, so Cornell's numbered subfolders ``01/ 02/ ...`` and layouts that sort the
kinds into folders of their own both load. Object ids (for the object-wise split) come from Cornell's ``z.txt``
(its processedData: "image id, object id, description, background" a line), found below the folder or given.

A folder may carry its camera (``camera.yaml`` at its top, the ``perceive --camera`` format: intrinsics, and
optionally a pose); without one it is read as Cornell's own rig, a Kinect v1 (:data:`CORNELL_FOCAL_PX`). The
camera-independent models need the focal length to see the scene at a fixed size in millimetres.
"""

from __future__ import annotations

import io
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from drake_grasp.errors import UserError
from drake_grasp.io import atomic_write_bytes, atomic_write_text, write_png
from drake_grasp.perception.camera import CameraModel
from drake_grasp.perception.rectangles import GraspRectangle, rotation_matrix

CORNELL_SHAPE = (480, 640)  # rows, columns of every Cornell image; a cloud's index is row * 640 + column
CLOUD_UNIT_M = 1e-3  # Cornell's clouds are in millimetres
METRES_BELOW = 20.0  # a cloud whose median range is under this is in metres, not millimetres
DEPTH_RANGE_M = (0.5, 2.5)  # the depth the RG-D image spreads over 0-255 (paper sec. V-A)
CROP_PX = 320  # the centre crop (paper sec. V-A)
INPUT_PX = 224  # the networks' input size, after the crop is resized
MAX_SHIFT_PX = 50  # augmentation: random translation up to this in x and in y
_CLOUD_FIELDS = ("x", "y", "z", "rgb", "index")
CAMERA_FILE = "camera.yaml"  # a folder's camera, at its top
# px: Cornell's Kinect v1 colour camera, as ROS's default Kinect intrinsics give it (fx = fy = 525 on 640x480); the
# folder publishes no calibration, so a folder without a camera file is read with this
CORNELL_FOCAL_PX = 525.0
_FILE_NAME = re.compile(r"pcd(\d+)(r\.png|cpos\.txt|cneg\.txt|d\.tiff?|\.txt)", re.IGNORECASE)


@dataclass(frozen=True)
class PointCloud:
    """A Cornell cloud: one point a pixel that had a return."""

    xyz: np.ndarray  # (N, 3) float, the file's unit (Cornell: mm, relative to the robot's base)
    rgb: np.ndarray  # (N,) float, PCL's colour packed into a float (Cornell's files hold 0)
    index: np.ndarray  # (N,) int, the pixel: row index // 640, column index % 640


@dataclass(frozen=True)
class CornellImage:
    """One labelled image of a Cornell folder: its files and its rectangles (rectangles with a NaN corner left out,
    as the reference loaders do). An image is a ``pcdXXXXcpos.txt`` with its ``pcdXXXXr.png``."""

    number: int  # the XXXX of pcdXXXX
    rgb_path: Path
    positives_path: Path
    negatives_path: Path | None
    cloud_path: Path | None
    depth_path: Path | None  # pcdXXXXd.tiff, when the folder has one
    positives: tuple[GraspRectangle, ...]
    negatives: tuple[GraspRectangle, ...]
    object_id: str | None  # from z.txt or the caller's mapping; None when neither names this image
    focal_px: float = CORNELL_FOCAL_PX  # the folder's camera's (the geometric mean of fx and fy)


def _read_lines(path: Path) -> list[str]:
    """A text file's lines, CRLF or LF, a UTF-8 byte-order mark dropped."""
    try:
        return path.read_bytes().decode("utf-8-sig").splitlines()
    except UnicodeDecodeError as e:
        raise UserError(f"{path}: not a text file (byte {e.start} is not UTF-8)") from None
    except OSError as e:
        raise UserError(f"{path}: cannot be read ({e.strerror})") from None


def read_rectangles(path: Path) -> list[GraspRectangle]:
    """A ``cpos``/``cneg`` file: four "x y" lines a rectangle (x a column, y a row); blank lines and trailing blanks
    ignored; a rectangle with a NaN corner skipped."""
    path = Path(path)
    corners: list[tuple[float, float]] = []
    for number, line in enumerate(_read_lines(path), 1):
        fields = line.split()
        if not fields:
            continue
        try:
            if len(fields) != 2:
                raise ValueError
            x, y = float(fields[0]), float(fields[1])
        except ValueError:
            raise UserError(f"{path}: line {number}: expected a corner 'x y', got {line.strip()!r}") from None
        if np.isinf(x) or np.isinf(y):
            raise UserError(f"{path}: line {number}: an infinite corner {line.strip()!r}")
        corners.append((x, y))
    if len(corners) % 4:
        raise UserError(f"{path}: {len(corners)} corner lines, not four a rectangle")
    rectangles = []
    for i in range(0, len(corners), 4):
        quad = np.array(corners[i:i + 4])
        if not np.isnan(quad).any():
            rectangles.append(GraspRectangle.from_corners(quad))
    return rectangles


def write_rectangles(path: Path, rectangles: Sequence[GraspRectangle]) -> Path:
    """Rectangles as Cornell lists them: four "x y" corner lines each, in Cornell's order."""
    lines = [f"{x:.3f} {y:.3f}\n" for r in rectangles for x, y in r.corners()]
    return atomic_write_text(path, "".join(lines))


def read_point_cloud(path: Path) -> PointCloud:
    """A PCD v0.7 ASCII file with fields x y z index (rgb optional), each of count 1, as Cornell's are, or an
    organised cloud without index (WIDTH 640, HEIGHT 480: a point a pixel in row order, NaN where no return, as
    PCL and Open3D write a depth camera's); header lines in any order, comments (#) and blank lines skipped.
    Indexes must lie in the 640x480 image."""
    path = Path(path)
    lines = _read_lines(path)
    fields: list[str] | None = None
    points: int | None = None
    size: dict[str, int] = {}
    data_at = None
    for number, line in enumerate(lines, 1):
        tokens = line.split()
        if not tokens or tokens[0].startswith("#"):
            continue
        key = tokens[0].upper()
        if key == "FIELDS":
            fields = [t.lower() for t in tokens[1:]]
        elif key == "COUNT" and any(t != "1" for t in tokens[1:]):
            raise UserError(f"{path}: line {number}: COUNT {' '.join(tokens[1:])}: only fields of count 1 are read")
        elif key in ("WIDTH", "HEIGHT") and len(tokens) > 1 and tokens[1].isdigit():
            size[key] = int(tokens[1])
        elif key == "POINTS" and len(tokens) > 1:  # some tools write "POINTS" with no number
            if not tokens[1].isdigit():
                raise UserError(f"{path}: line {number}: POINTS {tokens[1]!r} is not a count")
            points = int(tokens[1])
        elif key == "DATA":
            if tokens[1:] != ["ascii"]:
                raise UserError(f"{path}: line {number}: DATA {' '.join(tokens[1:])}: only ASCII PCD files are read")
            data_at = number
            break
        elif key not in ("VERSION", "SIZE", "TYPE", "COUNT", "WIDTH", "HEIGHT", "VIEWPOINT", "POINTS"):
            raise UserError(f"{path}: line {number}: {tokens[0]!r} is not a PCD header field")
    if data_at is None:
        raise UserError(f"{path}: no 'DATA ascii' line: not a PCD file")
    if fields is None:
        raise UserError(f"{path}: no FIELDS line before DATA")
    organised = "index" not in fields and (size.get("WIDTH"), size.get("HEIGHT")) == CORNELL_SHAPE[::-1]
    missing = [f for f in ("x", "y", "z", *(() if organised else ("index",))) if f not in fields]
    if missing:
        raise UserError(f"{path}: FIELDS {' '.join(fields)} lacks {' '.join(missing)}")
    rows = [(number, line) for number, line in enumerate(lines[data_at:], data_at + 1) if line.strip()]
    try:
        values = (np.loadtxt([line for _, line in rows], dtype=float, ndmin=2).reshape(len(rows), len(fields))
                  if rows else np.empty((0, len(fields))))
    except ValueError:
        for number, line in rows:
            tokens = line.split()
            try:
                if len(tokens) != len(fields):
                    raise ValueError
                [float(t) for t in tokens]
            except ValueError:
                raise UserError(f"{path}: line {number}: expected {len(fields)} numbers ({' '.join(fields)}), "
                                f"got {line.strip()!r}") from None
        raise UserError(f"{path}: its point lines do not parse as a table of {len(fields)} columns") from None
    if points is not None and points != len(rows):
        raise UserError(f"{path}: POINTS {points} but {len(rows)} point lines")
    if organised:
        if len(rows) != CORNELL_SHAPE[0] * CORNELL_SHAPE[1]:
            raise UserError(f"{path}: an organised {CORNELL_SHAPE[1]}x{CORNELL_SHAPE[0]} cloud with {len(rows)} points")
        values = np.column_stack([values, np.arange(len(rows))])
        fields = [*fields, "index"]
        values = values[np.isfinite(values[:, [fields.index(a) for a in "xyz"]]).all(axis=1)]
        rows = [rows[int(i)] for i in values[:, -1]]
    index = values[:, fields.index("index")]
    bad = np.flatnonzero((index != np.round(index)) | (index < 0) | (index >= CORNELL_SHAPE[0] * CORNELL_SHAPE[1]))
    if bad.size:
        number, line = rows[bad[0]]
        raise UserError(f"{path}: line {number}: index {line.split()[fields.index('index')]} is not a pixel of a "
                        f"{CORNELL_SHAPE[1]}x{CORNELL_SHAPE[0]} image")
    rgb = values[:, fields.index("rgb")] if "rgb" in fields else np.zeros(len(rows))
    xyz = values[:, [fields.index("x"), fields.index("y"), fields.index("z")]]
    return PointCloud(xyz=xyz, rgb=rgb, index=index.astype(np.int64))


def write_point_cloud(path: Path, cloud: PointCloud) -> Path:
    """A cloud as a PCD v0.7 ASCII file with Cornell's fields x y z rgb index."""
    n = len(cloud.index)
    header = (f"# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS {' '.join(_CLOUD_FIELDS)}\n"
              f"SIZE 4 4 4 4 4\nTYPE F F F F U\nCOUNT 1 1 1 1 1\nWIDTH {n}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\n"
              f"POINTS {n}\nDATA ascii\n")
    body = io.StringIO()
    table = np.column_stack([cloud.xyz, cloud.rgb, cloud.index]).reshape(n, 5)
    np.savetxt(body, table, fmt=["%.7g", "%.7g", "%.7g", "%.9g", "%d"])
    return atomic_write_text(path, header + body.getvalue())


def depth_from_cloud(cloud: PointCloud) -> np.ndarray:
    """480x640 float32 depth in metres from a Cornell cloud, NaN where no point fell: each point's range
    sqrt(x^2 + y^2 + z^2) (from the robot's base, where Cornell's coordinates start) at pixel
    (index // 640, index % 640), as the reference loaders take it (their ``pcdXXXXd.tiff``). Cornell's clouds
    are in millimetres; one whose median range is under METRES_BELOW is taken to be in metres (as PCL's and
    Open3D's are: no depth camera sees a scene 20 mm away)."""
    depth = np.full(CORNELL_SHAPE, np.nan, np.float32)
    rows, cols = np.divmod(cloud.index, CORNELL_SHAPE[1])
    ranges = np.linalg.norm(cloud.xyz, axis=1)
    unit = 1.0 if ranges.size and np.median(ranges) < METRES_BELOW else CLOUD_UNIT_M
    depth[rows, cols] = ranges * unit
    return depth


def inpaint_depth(depth: np.ndarray) -> np.ndarray:
    """Holes (NaN, inf, 0 or less) filled by ``cv2.inpaint`` (Navier-Stokes, radius 1 px), as the reference loaders
    fill them; float32."""
    depth = np.asarray(depth, np.float32)
    holes = ~np.isfinite(depth) | (depth <= 0)
    if holes.all():
        raise ValueError("a depth image with no depth to inpaint from")
    if not holes.any():
        return depth.copy()
    return cv2.inpaint(np.where(holes, 0, depth).astype(np.float32), holes.astype(np.uint8), 1, cv2.INPAINT_NS)


def _decode(path: Path, flags: int) -> np.ndarray:
    try:
        image = cv2.imdecode(np.frombuffer(path.read_bytes(), np.uint8), flags)
    except OSError as e:
        raise UserError(f"{path}: cannot be read ({e.strerror})") from None
    if image is None:
        raise UserError(f"{path}: not an image OpenCV can read")
    return image


def read_rgb(path: Path) -> np.ndarray:
    """A colour image (``pcdXXXXr.png``) as HxWx3 uint8 in RGB order."""
    return cv2.cvtColor(_decode(Path(path), cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)


def read_depth_tiff(path: Path) -> np.ndarray:
    """A one-channel depth image (``pcdXXXXd.tiff``, metres) as HxW float32."""
    path = Path(path)
    depth = _decode(path, cv2.IMREAD_UNCHANGED)
    if depth.ndim == 3 and depth.shape[2] == 1:
        depth = depth[:, :, 0]
    if depth.ndim != 2:
        raise UserError(f"{path}: a depth image has one channel, this one has {depth.shape[2]}")
    return depth.astype(np.float32)


def write_depth_tiff(path: Path, depth: np.ndarray) -> Path:
    """HxW depth in metres as a float32 TIFF (``pcdXXXXd.tiff``)."""
    ok, buffer = cv2.imencode(".tiff", np.asarray(depth, np.float32))
    if not ok:
        raise OSError(f"{path}: TIFF encoding failed")
    return atomic_write_bytes(path, buffer.tobytes())


def read_depth(image: CornellImage) -> np.ndarray:
    """An image's depth in metres, HxW float32: its ``pcdXXXXd.tiff`` when it has one, else from its cloud
    (:func:`depth_from_cloud`, holes inpainted). Save the latter with :func:`write_depth_tiff` to load it faster."""
    if image.depth_path is not None:
        return read_depth_tiff(image.depth_path)
    if image.cloud_path is None:
        raise UserError(f"{image.rgb_path}: image {image.number:04d} has neither a depth TIFF nor a point cloud "
                        f"(pcd{image.number:04d}d.tiff, pcd{image.number:04d}.txt)")
    cloud = read_point_cloud(image.cloud_path)
    if not np.isfinite(cloud.xyz).all(axis=1).any():
        raise UserError(f"{image.cloud_path}: no point with a finite position")
    return inpaint_depth(depth_from_cloud(cloud))


def read_object_ids(path: Path) -> dict[int, str]:
    """Image number -> object id from a ``z.txt``-style file: a line "image object [anything]" (Cornell's z.txt has
    one line a rectangle, so images repeat; they must keep their object)."""
    path = Path(path)
    ids: dict[int, str] = {}
    for number, line in enumerate(_read_lines(path), 1):
        tokens = line.split()
        if not tokens:
            continue
        if len(tokens) < 2 or not tokens[0].isdigit():
            raise UserError(f"{path}: line {number}: expected 'image-number object-id ...', got {line.strip()!r}")
        image, obj = int(tokens[0]), tokens[1]
        if ids.setdefault(image, obj) != obj:
            raise UserError(f"{path}: line {number}: image {tokens[0]} is object {obj} here but {ids[image]} above")
    if not ids:
        raise UserError(f"{path}: no object ids in it")
    return ids


def find_cornell(root: Path, object_ids: Mapping[int, str] | Path | None = None) -> list[CornellImage]:
    """Every labelled image below ``root``, by number, its rectangles read. ``object_ids`` maps image numbers to
    object ids, or names a z.txt-style file; without it, a ``z.txt`` below ``root`` gives them when there is one."""
    root = Path(root)
    if not root.is_dir():
        raise UserError(f"{root}: not a folder")
    files: dict[tuple[int, str], Path] = {}
    z_files = []
    for path in sorted(p for p in root.rglob("*") if p.is_file()):
        if path.name == "z.txt":
            z_files.append(path)
        match = _FILE_NAME.fullmatch(path.name)
        if match is None:
            continue
        kind = match.group(2).lower()
        key = (int(match.group(1)), "d.tiff" if kind == "d.tif" else kind)
        if key in files:
            raise UserError(f"{path}: image {key[0]:04d}'s {key[1]} file is also {files[key]}")
        files[key] = path
    if object_ids is None and len(z_files) > 1:
        raise UserError(f"{root}: several z.txt files ({', '.join(map(str, z_files))}): give the object ids")
    if object_ids is None and z_files:
        object_ids = z_files[0]
    if isinstance(object_ids, (str, Path)):
        object_ids = read_object_ids(Path(object_ids))
    images, focal = [], folder_focal(root)
    for number in sorted(n for n, kind in files if kind == "cpos.txt"):
        if (number, "r.png") not in files:
            raise UserError(f"{files[number, 'cpos.txt']}: no pcd{number:04d}r.png below {root} for these rectangles")
        negatives_path = files.get((number, "cneg.txt"))
        images.append(CornellImage(
            number=number, rgb_path=files[number, "r.png"], positives_path=files[number, "cpos.txt"],
            negatives_path=negatives_path, cloud_path=files.get((number, ".txt")),
            depth_path=files.get((number, "d.tiff")), positives=tuple(read_rectangles(files[number, "cpos.txt"])),
            negatives=tuple(read_rectangles(negatives_path)) if negatives_path else (),
            object_id=None if object_ids is None else object_ids.get(number), focal_px=focal))
    if not images:
        raise UserError(f"{root}: no Cornell images in it or below it (pcdXXXXcpos.txt with pcdXXXXr.png)")
    return images


def folder_focal(root: Path) -> float:
    """The focal length (px) of a Cornell folder's camera: its ``camera.yaml``'s, else Cornell's Kinect's."""
    path = Path(root) / CAMERA_FILE
    if not path.is_file():
        return CORNELL_FOCAL_PX
    return CameraModel.from_yaml(path).focal_px


def write_cornell_image(folder: Path, number: int, rgb: np.ndarray, positives: Sequence[GraspRectangle],
                        negatives: Sequence[GraspRectangle] = (), *, depth: np.ndarray | None = None,
                        cloud: PointCloud | None = None) -> None:
    """One image in Cornell's format: ``pcdXXXXr.png`` (``rgb`` in RGB order), ``cpos``/``cneg`` rectangles and,
    when given, ``pcdXXXXd.tiff`` (``depth`` in metres) and the cloud ``pcdXXXX.txt``."""
    stem = Path(folder) / f"pcd{number:04d}"
    write_png(stem.with_name(stem.name + "r.png"), np.asarray(rgb, np.uint8))
    write_rectangles(stem.with_name(stem.name + "cpos.txt"), positives)
    write_rectangles(stem.with_name(stem.name + "cneg.txt"), negatives)
    if depth is not None:
        write_depth_tiff(stem.with_name(stem.name + "d.tiff"), depth)
    if cloud is not None:
        write_point_cloud(stem.with_name(stem.name + ".txt"), cloud)


def rgd_image(rgb: np.ndarray, depth: np.ndarray) -> np.ndarray:
    """The paper's RG-D image (sec. V-A): RGB with its blue channel replaced by the depth, 0.5-2.5 m spread
    linearly over 0-255 (nearer clipped to 0, further to 255; white is far) and no depth (NaN, inf) as 0."""
    rgb, depth = np.asarray(rgb), np.asarray(depth, float)
    if rgb.shape != depth.shape + (3,):
        raise ValueError(f"an RGB image {rgb.shape} and a depth image {depth.shape} of different sizes")
    near, far = DEPTH_RANGE_M
    grey = np.clip((np.nan_to_num(depth, nan=near, posinf=near, neginf=near) - near) / (far - near), 0, 1) * 255
    rgd = rgb.astype(np.uint8).copy()
    rgd[:, :, 2] = np.rint(grey).astype(np.uint8)
    return rgd


def input_transform(image_shape: tuple[int, int], shift: tuple[float, float] = (0.0, 0.0), angle: float = 0.0, *,
                    crop_px: int = CROP_PX, input_px: int = INPUT_PX, centre: tuple[float, float] | None = None,
                    scale: float = 1.0, mirror: bool = False) -> np.ndarray:
    """2x3 pixel map from a full image (rows, columns) to a network's input: the ``crop_px`` square about ``centre``
    (x, y; default the image's: the paper's centre 320x320 crop), shifted by ``shift`` (dx, dy) px, turned by
    ``angle`` rad counter-clockwise on screen and scaled by ``scale`` about the crop's centre, mirrored left-right
    with ``mirror``, resized to ``input_px`` (pixel edges kept, as ``cv2.resize`` does)."""
    rows, cols = image_shape
    x, y = centre if centre is not None else ((cols - 1) / 2, (rows - 1) / 2)
    c = (crop_px - 1) / 2
    crop = np.array([[1.0, 0.0, shift[0] - (x - c)], [0.0, 1.0, shift[1] - (y - c)], [0.0, 0.0, 1.0]])
    grow = np.array([[scale, 0.0, (1 - scale) * c], [0.0, scale, (1 - scale) * c], [0.0, 0.0, 1.0]])
    turn = grow @ np.vstack([rotation_matrix(angle, (c, c)), [0.0, 0.0, 1.0]])
    flip = np.array([[-1.0, 0.0, 2 * c], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]) if mirror else np.eye(3)
    f = input_px / crop_px
    resize = np.array([[f, 0.0, (f - 1) / 2], [0.0, f, (f - 1) / 2], [0.0, 0.0, 1.0]])
    return (resize @ flip @ turn @ crop)[:2]


def to_input(image: np.ndarray, rectangles: Sequence[GraspRectangle], shift: tuple[float, float] = (0.0, 0.0),
             angle: float = 0.0) -> tuple[np.ndarray, list[GraspRectangle]]:
    """An image (HxW or HxWxC) and its rectangles through :func:`input_transform`, in one bilinear warp of the
    whole image: what a shift or turn brings into the crop comes from the image around it, what lies outside the
    image is 0. Rectangles are kept even where they leave the input."""
    matrix = input_transform(image.shape[:2], shift, angle)
    warped = cv2.warpAffine(image, matrix, (INPUT_PX, INPUT_PX), flags=cv2.INTER_LINEAR,
                            borderMode=cv2.BORDER_CONSTANT, borderValue=0)
    return warped, [r.transformed(matrix) for r in rectangles]


def augment(image: np.ndarray, rectangles: Sequence[GraspRectangle],
            rng: np.random.Generator) -> tuple[np.ndarray, list[GraspRectangle]]:
    """One augmented copy as the paper makes them (sec. V-A; it draws 125 an image): the centre 320x320 crop
    translated by up to 50 px in x and in y (uniform), turned by 0-360 deg (uniform), resized to 224; the labels
    moved with it (:func:`to_input`). The same generator state gives the same copy."""
    shift = rng.uniform(-MAX_SHIFT_PX, MAX_SHIFT_PX, size=2)
    angle = rng.uniform(0.0, 2 * np.pi)
    return to_input(image, rectangles, (float(shift[0]), float(shift[1])), float(angle))


def _split_sizes(n: int, test_fraction: float, what: str) -> int:
    if not 0 < test_fraction < 1:
        raise ValueError(f"a test fraction is between 0 and 1, got {test_fraction}")
    n_test = round(n * test_fraction)
    if not 0 < n_test < n:
        raise UserError(f"{n} {what} cannot be split {1 - test_fraction:.0%} / {test_fraction:.0%} with both sides "
                        "non-empty")
    return n_test


def image_wise_split(images: Sequence[CornellImage], rng: np.random.Generator,
                     test_fraction: float = 0.2) -> tuple[list[CornellImage], list[CornellImage]]:
    """(train, test): the images shuffled, ``round(test_fraction * n)`` of them to test; each side by number. The
    paper does not give its split; 0.2 is one fold of the usual five."""
    n_test = _split_sizes(len(images), test_fraction, "images")
    order = rng.permutation(len(images))
    test = set(order[:n_test].tolist())
    return ([im for i, im in enumerate(images) if i not in test], [im for i, im in enumerate(images) if i in test])


def object_wise_split(images: Sequence[CornellImage], rng: np.random.Generator,
                      test_fraction: float = 0.2) -> tuple[list[CornellImage], list[CornellImage]]:
    """(train, test) with no object on both sides: the distinct objects shuffled, ``round(test_fraction * n)`` of
    them to test with all their images; each side by number. Every image needs an object id (z.txt or a mapping
    given to :func:`find_cornell`)."""
    unknown = [im for im in images if im.object_id is None]
    if unknown:
        raise UserError(f"{unknown[0].positives_path}: image {unknown[0].number:04d} has no object id ({len(unknown)} "
                        "images lack one): put Cornell's z.txt in the folder or give find_cornell object_ids")
    objects = sorted({im.object_id for im in images})
    n_test = _split_sizes(len(objects), test_fraction, "objects")
    test = {objects[i] for i in rng.permutation(len(objects))[:n_test]}
    return ([im for im in images if im.object_id not in test], [im for im in images if im.object_id in test])
