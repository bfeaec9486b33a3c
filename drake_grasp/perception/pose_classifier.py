"""Pose-class perception (Yu et al.): colour-dictionary segmentation, one crop per segment, the MPCNN's class.

A colour camera alone sees the objects on a table: :func:`~drake_grasp.perception.segmentation.segment` finds
them (Algorithm 1), each segment is cut as a 46x46 grey crop of a fixed square of the table about it, seen
from above (:func:`table_window_crop`, the crop the database was made of), and the MPCNN names its object-pose class.
The class gives the object and its yaw (the class centre, taken from the camera's line of sight as the
database's classes are, :func:`world_yaw`); the segment's centroid ray meets the plane of the object's centre
above the table (the calibrated camera's extrinsics) for its position, which the object's known looks
(:class:`ObjectModel`: where its segment's centroid falls on it, or a part of one colour) turn into its
centre O. Nothing here reads the simulator: the
camera is the calibrated one, the table's height the one that calibration measured.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np
import torch

from drake_grasp.perception.camera import CameraModel
from drake_grasp.perception.detections import PoseClassDetection, SceneDetection
from drake_grasp.perception.drawing import draw_label
from drake_grasp.perception.pose_classes import pose_classes
from drake_grasp.perception.segmentation import ColourDictionary, Segment, grey_world, segment

CROP = 46  # px, the MPCNN's input
PAD = 0.15  # of the segment's larger side, around it (without a calibrated camera)
WINDOW_M = 0.28  # m: the side of the square of table a crop shows (the longest object, the screwdriver, is 0.23 m)
VIEW = "table"  # a calibrated crop's view: the table seen from straight above (its records' "view")


def crop_corners(found: Segment, camera: CameraModel | None = None, table_height: float | None = None,
                 window_m: float = WINDOW_M) -> np.ndarray:
    """(4, 2) image points (u, v) that segment ``found``'s crop's corners show, in the order top-left, top-right,
    bottom-right, bottom-left. With the calibrated ``camera`` and the table's height: a ``window_m`` square of the
    table about the point under the segment's box centre (the same scale whatever part of the object a light
    lets the segmentation find), seen from straight above: its columns run to the right of the camera's line of
    sight, its rows along the line of sight away from the camera. The camera's look down then foreshortens
    nothing (an object along the line of sight is as long in the crop as one across it) and, the crop's axes
    being a rotation of the table's, a yaw on the table is a plain rotation of the crop. Else the segment's box,
    squared and padded."""
    x, y, w, h = found.box
    cx, cy = x + w / 2, y + h / 2
    if camera is not None and table_height is not None:
        p = camera.ray_to_plane(np.array([[cx, cy]]), table_height)[0]
        forward = p - camera.X_WC.translation()
        forward[2] = 0.0
        if np.all(np.isfinite(p)) and np.linalg.norm(forward) > 1e-9:
            forward /= np.linalg.norm(forward)
            right = np.cross(forward, [0.0, 0.0, 1.0])
            half = window_m / 2
            corners = p + half * np.array([-right - forward, right - forward, right + forward, forward - right])
            return camera.project(corners)[0]
    half = np.ceil(max(w, h) * (1 + 2 * PAD)) / 2
    return np.array([[cx - half, cy - half], [cx + half, cy - half], [cx + half, cy + half], [cx - half, cy + half]])


def cut(image: np.ndarray, corners: np.ndarray, oversample: int = 2) -> np.ndarray:
    """The quadrilateral of ``image`` with ``corners`` (:func:`crop_corners`; edges replicated beyond the frame)
    as a CROP x CROP square: warped at ``oversample`` times that size, then area-averaged down."""
    n = CROP * oversample
    square = np.float32([[-0.5, -0.5], [n - 0.5, -0.5], [n - 0.5, n - 0.5], [-0.5, n - 0.5]])
    warp = cv2.getPerspectiveTransform(np.float32(corners), square)
    big = cv2.warpPerspective(image, warp, (n, n), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    return cv2.resize(big, (CROP, CROP), interpolation=cv2.INTER_AREA)


def table_window_crop(rgb: np.ndarray, found: Segment, camera: CameraModel | None = None,
                      table_height: float | None = None, window_m: float = WINDOW_M) -> np.ndarray:
    """The 46x46 grey crop the MPCNN sees of segment ``found`` (:func:`crop_corners`)."""
    grey = cv2.cvtColor(np.ascontiguousarray(rgb[:, :, :3]), cv2.COLOR_RGB2GRAY)
    return cut(grey, crop_corners(found, camera, table_height, window_m))


def bearing_deg(p_WC: np.ndarray, p_W: np.ndarray) -> float:
    """The heading (deg, about the vertical, from W's x) of the line of sight from p_WC to p_W."""
    d = np.asarray(p_W, float) - np.asarray(p_WC, float)
    return float(np.degrees(np.arctan2(d[1], d[0])))


def world_yaw(class_yaw_deg: float, p_WC: np.ndarray, p_WO: np.ndarray, p_W_reference: np.ndarray) -> float:
    """The world yaw (deg) of an object at p_WO whose class yaw (relative to the line of sight, equal to the
    world yaw at the database's reference point p_W_reference) is ``class_yaw_deg``: a camera sees a yaw
    relative to its line of sight, which turns as the object moves across the table."""
    return class_yaw_deg + bearing_deg(p_WC, p_WO) - bearing_deg(p_WC, p_W_reference)


@dataclass(frozen=True)
class ObjectModel:
    """What the robot knows of an object's looks, for its position from a colour camera: the height of its
    centre O above the table lying and standing (None: it has no upright class), where along O's x axis its
    segment's centroid falls, and optionally a part of one colour (a screwdriver's red handle) whose pixels
    locate it better: the part's centre on O's x, and the chromaticity (channel, least share of R + G + B,
    on a grey-world balanced frame) that picks its pixels. With ``orient_by_part`` the part also tells which
    way O's x points, where the class cannot (a pen's classes span 180 deg): from the part towards the
    segment's centroid when ``segment_x`` > ``part_x``."""

    lying_height: float
    standing_height: float | None = None
    segment_x: float = 0.0
    part_x: float | None = None
    part_channel: int = 0
    part_share: float = 0.5
    part_min_pixels: int = 40
    orient_by_part: bool = False


LABEL_FLOOR = 0.01  # an object this unlikely for a segment is not named there (the segment is left unnamed)
LABEL_CHOICES = 3  # the objects most likely for a segment that the labelling tries there
LABEL_SEGMENTS = 8  # the largest segments the labelling names jointly; smaller ones go unnamed


def label_segments(probabilities: np.ndarray, classes: tuple) -> list[int | None]:
    """Each segment's class (``probabilities``: segments x classes, the MPCNN's softmax; largest segment first)
    under the most probable labelling of the frame in which no object names two segments: each object's
    probability the sum over its classes, its class the likeliest of them; a segment left unnamed (None) costs
    LABEL_FLOOR. So the segment that is the box is the box's even where the largest one looks a little more like
    one, and a part cut off an object (a screwdriver's far marker) does not take the object's name from it."""
    names = sorted({c.object for c in classes})
    of_object = np.array([[c.object == name for c in classes] for name in names], float)  # objects x classes
    per_object = probabilities @ of_object.T  # segments x objects
    best_class = [[int(np.argmax(np.where(of_object[k] > 0, p, -1.0))) for k in range(len(names))]
                  for p in probabilities]
    count = min(len(probabilities), LABEL_SEGMENTS)
    choices = [[int(k) for k in np.argsort(-per_object[i])[:LABEL_CHOICES] if per_object[i, k] >= LABEL_FLOOR]
               for i in range(count)]
    floor = np.log(LABEL_FLOOR)
    best: tuple[float, list[int | None]] = (-np.inf, [None] * count)

    def search(i: int, used: frozenset[int], score: float, labels: list[int | None]) -> None:
        nonlocal best
        if score <= best[0]:
            return  # no labelling of the rest does better: every term is at most log 1 = 0
        if i == count:
            best = (score, labels)
            return
        for k in choices[i]:
            if k not in used:
                search(i + 1, used | {k}, score + float(np.log(per_object[i, k])), [*labels, k])
        search(i + 1, used, score + floor, [*labels, None])

    search(0, frozenset(), 0.0, [])
    return [None if k is None else best_class[i][k] for i, k in enumerate(best[1])] + [None] * (
        len(probabilities) - count)


@dataclass
class PoseClassifier:
    """The pose-class estimator: segmentation + MPCNN on a calibrated camera's colour frames.

    ``models``: per object, its :class:`ObjectModel`; ``reference_W``: the table point at which the classes' yaws
    are world yaws (the database's free-area centre); ``roi``: the table's free area in the image (HxW bool),
    where segments are looked for."""

    dictionary: ColourDictionary
    model: torch.nn.Module
    camera: CameraModel  # calibrated: intrinsics and extrinsics
    table_height: float
    reference_W: np.ndarray
    models: dict[str, ObjectModel]
    roi: np.ndarray | None = None
    window_m: float = WINDOW_M
    min_pixels: int = 150
    classes: tuple = field(default_factory=pose_classes)

    def estimate(self, rgb: np.ndarray, depth: np.ndarray | None = None, camera: CameraModel | None = None
                 ) -> SceneDetection:
        """Every segment of the frame, classified (``depth`` is not used: the paper's camera has none; the
        calibrated camera stands in for ``camera``)."""
        segments = segment(rgb, self.dictionary, min_pixels=self.min_pixels, roi=self.roi)
        if not segments:
            return SceneDetection.invalid("nothing segmented on the table", segments=0)
        crops = np.stack([table_window_crop(rgb, s, self.camera, self.table_height, self.window_m)
                          for s in segments]).astype(np.float32)
        with torch.no_grad():
            probabilities = torch.softmax(self.model(torch.from_numpy(crops[:, None])), dim=1).numpy()
        p_WC = self.camera.X_WC.translation()
        balanced = None
        objects = []
        for s, p, index in zip(segments, probabilities, label_segments(probabilities, self.classes)):
            named = index is not None  # else a segment the objects' names are spent on: a part, or none of them
            index = int(np.argmax(p)) if index is None else index
            c = self.classes[index]
            model = self.models[c.object]
            height = self.table_height + (model.standing_height if c.upright else model.lying_height)
            p_segment = self.camera.ray_to_plane(np.array([s.centroid_uv]), height)[0]
            yaw = 0.0 if c.yaw_centre_deg is None else np.radians(
                world_yaw(c.yaw_centre_deg, p_WC, p_segment, self.reference_W))
            axis = np.array([np.cos(yaw), np.sin(yaw), 0.0])
            p_WO, located = p_segment - (0.0 if c.upright else model.segment_x) * axis, "segment"
            if model.part_x is not None and not c.upright:
                if balanced is None:
                    balanced = grey_world(rgb).astype(np.float32)
                part = self._part_centroid(balanced, s, model)
                if part is not None:
                    p_part = self.camera.ray_to_plane(part[None], height)[0]
                    if model.orient_by_part and (p_segment - p_part) @ axis * (model.segment_x - model.part_x) < 0:
                        axis, yaw = -axis, yaw + np.pi  # the same class, the object's x the other way
                    p_WO = p_part - model.part_x * axis
                    located = "part"
            objects.append(PoseClassDetection(
                valid=named and bool(np.all(np.isfinite(p_WO))), quality=float(p[index]), object=c.object,
                pose_class=index, upright=c.upright, yaw=float(yaw), centroid_uv=s.centroid_uv, p_WO=p_WO,
                reason="" if named else f"another segment is the {c.object}",
                details={"box": list(s.box), "pixels": s.pixels, "located_by": located}))
        return SceneDetection(valid=True, quality=max(o.quality for o in objects), objects=objects,
                              details={"segments": len(segments)})

    @staticmethod
    def _part_centroid(balanced: np.ndarray, found: Segment, model: ObjectModel) -> np.ndarray | None:
        """The image centroid (u, v) of the segment's pixels of the model's part colour (None: too few)."""
        x, y, w, h = found.box
        window = balanced[y:y + h, x:x + w]
        share = window[:, :, model.part_channel] / np.maximum(window.sum(axis=2), 1.0)
        rows, cols = np.nonzero(found.mask & (share > model.part_share))
        if len(rows) < model.part_min_pixels:
            return None
        return np.array([x + cols.mean(), y + rows.mean()])


def annotate(rgb: np.ndarray, detection: SceneDetection, camera: CameraModel, *, row: int = 0) -> np.ndarray:
    """Each segment's box and its class (object, class index, yaw, probability) drawn on ``rgb`` beside the box
    (``row``: the caption row, unused: the labels sit at their segments)."""
    out = np.ascontiguousarray(rgb[:, :, :3]).copy()
    for o in getattr(detection, "objects", []):
        x, y, w, h = o.details["box"]
        cv2.rectangle(out, (x, y), (x + w, y + h), (255, 255, 0), 1)
        yaw = "upright" if o.upright else f"{np.degrees(o.yaw):.0f} deg"
        label = f"{o.object} c{o.pose_class} {yaw} p={o.quality:.2f}"
        draw_label(out, label, (x, max(12, y - 4)), (255, 255, 0), scale=0.4)
    return out
