"""Per-object gaze features [gx, gy, ratio], as the paper defines them (DESIGN.md), and one
documented extension.

Feature sets (a checkpoint records which one it was trained on):
- "paper": [gx / W, gy / H, ratio].
- "paper+offset": the same, plus the gaze's offset from the box centre, (gx - cx) / W and
  (gy - cy) / H, and the log of that distance over the scene diagonal. The ratio is relative
  to the box's size, so on its own it cannot tell a far gaze on a large object from a near
  gaze on a small one; the offset gives the network the distance itself, and its log keeps
  near distances apart after z-scoring (measured on GAIPAT, docs/results.md).

For an object o with box centre c: d1 = |c - vertex| (half the box diagonal) and
d2 = |c - g|; ratio = d1 / d2, so ratio > 1 means the gaze is inside the circle that circumscribes
the box. The distances are taken in pixels (ratio has no unit); gx, gy are divided by the scene
width and height, so one model serves any camera.

The guard where d2 -> 0: ratio is capped at RATIO_MAX (d2 is floored at d1 / RATIO_MAX), and a
degenerate box has d1 floored at MIN_HALF_DIAGONAL_PX. Hand-written because no library has it;
everything is vectorised numpy so the same function serves offline windows and the online scorer.
"""

from __future__ import annotations

import numpy as np

RATIO_MAX = 10.0
FEATURE_SETS = {"paper": 3, "paper+offset": 6}
LOG_DISTANCE_COLUMN = 5  # of "paper+offset": log(distance / diagonal)
OFFSET_DISTANCE_FLOOR = 1e-3  # of the scene diagonal: log-distance stays finite at the centre
MIN_HALF_DIAGONAL_PX = 0.5


def feature_count(feature_set: str) -> int:
    try:
        return FEATURE_SETS[feature_set]
    except KeyError:
        raise ValueError(f"unknown feature set {feature_set!r}; "
                         f"use one of {', '.join(FEATURE_SETS)}") from None


def object_features(gx, gy, boxes, scene_size: tuple[int, int],
                    feature_set: str = "paper") -> np.ndarray:
    """(n, F) float64 [gx / W, gy / H, ratio, ...] for gaze points (n,) against boxes (n, 4) or
    (4,); F and the extra columns are those of `feature_set`.

    NaN gaze or a NaN box gives a NaN row: the caller decides what missing gaze means
    (windows.py holds the last gaze through blinks).
    """
    gx = np.asarray(gx, dtype=np.float64)
    gy = np.asarray(gy, dtype=np.float64)
    boxes = np.asarray(boxes, dtype=np.float64)
    width, height = float(scene_size[0]), float(scene_size[1])
    if width <= 0 or height <= 0:
        raise ValueError(f"scene size must be positive, got {scene_size!r}")
    x0, y0, x1, y1 = boxes[..., 0], boxes[..., 1], boxes[..., 2], boxes[..., 3]
    cx = (x0 + x1) * 0.5
    cy = (y0 + y1) * 0.5
    d1 = np.maximum(np.hypot(x1 - cx, y1 - cy), MIN_HALF_DIAGONAL_PX)
    distance = np.hypot(gx - cx, gy - cy)
    d2 = np.maximum(distance, d1 / RATIO_MAX)
    ratio = d1 / d2
    out = np.empty(np.broadcast(gx, cx).shape + (feature_count(feature_set),), dtype=np.float64)
    out[..., 0] = gx / width
    out[..., 1] = gy / height
    out[..., 2] = ratio
    if feature_set == "paper+offset":
        out[..., 3] = (gx - cx) / width
        out[..., 4] = (gy - cy) / height
        diagonal = np.hypot(width, height)
        out[..., LOG_DISTANCE_COLUMN] = np.log(np.maximum(distance / diagonal,
                                                          OFFSET_DISTANCE_FLOOR))
    return out
