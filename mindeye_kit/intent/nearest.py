"""The `nearest` baseline: the object whose box centre is nearest the median gaze of the last
second, as an intent classifier, so that any model can be compared with a one-line heuristic
on the same windows, candidates and trigger.

On GAIPAT's grasps this rule picks the grasped block about 0.8 of the time (docs/results.md),
more than the paper's network trained on the paper's features. It needs no training.

It reads the `paper+offset` feature set: columns 3 and 4 are the gaze's offset from the box
centre over the scene width and height, so the median offset of a window's rows with gaze
times (W, H) is the pixel vector from the box centre to the median gaze (a median commutes
with a positive scale). p = exp(-d / (scale * diagonal)), so the nearest object scores
highest, and at the default scale p > 0.5 when the median gaze lies within 3.5 % of the scene
diagonal of the centre (5.6 deg on a Pupil Invisible scene, 2.6 cm on GAIPAT's table).

The distance is in pixels only when the classifier knows the scene size: the online scorer
sets `scene_size` (online.py). Without it (offline windows with no scene at hand) the offsets
are taken as they are, which is pixels over a square scene.
"""

from __future__ import annotations

import numpy as np

from ..gaze.windows import WindowSpec
from . import DEFAULT_RATE_HZ, DEFAULT_WINDOW, NEAREST_SCALE

OFFSET_COLUMNS = (3, 4)  # of "paper+offset": (gx - cx) / W, (gy - cy) / H
RATIO_COLUMN = 2  # > 0 exactly where the row has gaze ("no gaze" rows are all zeros)


class NearestClassifier:
    """`score(windows)` -> exp(-distance of the median gaze from the box centre / scale)."""

    features = "paper+offset"

    def __init__(self, scale: float = NEAREST_SCALE, feature_rate_hz: float = DEFAULT_RATE_HZ,
                 window: int = DEFAULT_WINDOW):
        if scale <= 0:
            raise ValueError(f"nearest scale must be > 0, got {scale}")
        self.scale = float(scale)
        self.feature_rate_hz = float(feature_rate_hz)
        self.window = int(window)
        self.scene_size: tuple[int, int] | None = None
        self.spec = WindowSpec(rate_hz=self.feature_rate_hz, window=self.window,
                               features=self.features)

    def distance(self, windows: np.ndarray) -> np.ndarray:
        """(n,) distance of the median gaze from the box centre over the scene diagonal;
        inf for a window without gaze."""
        windows = np.asarray(windows, np.float64)
        has = windows[:, :, RATIO_COLUMN] > 0
        offsets = np.where(has[:, :, None], windows[:, :, list(OFFSET_COLUMNS)], np.nan)
        median = _nan_median_rows(offsets, has.sum(axis=1))
        width, height = self.scene_size or (1.0, 1.0)
        d = np.hypot(median[:, 0] * width, median[:, 1] * height) / np.hypot(width, height)
        return np.where(np.isfinite(d), d, np.inf)

    def score(self, windows: np.ndarray) -> np.ndarray:
        windows = np.asarray(windows)
        if windows.shape[0] == 0:
            return np.zeros(0, np.float32)
        return np.exp(-self.distance(windows) / self.scale).astype(np.float32)

    def config(self) -> dict:
        return {"scale": self.scale}


def _nan_median_rows(values: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """Median over axis 1 of (n, T, C) values whose NaNs are the missing ones (`counts` valid
    per row); NaN where a row has none. np.nanmedian gives the same, 50 times slower on the
    small windows the online scorer scores at every grid sample."""
    ordered = np.sort(values, axis=1)  # NaN sorts last
    lo = np.maximum(counts - 1, 0) // 2
    hi = counts // 2
    rows = np.arange(values.shape[0])
    median = 0.5 * (ordered[rows, lo] + ordered[rows, np.minimum(hi, values.shape[1] - 1)])
    median[counts == 0] = np.nan
    return median
