"""Fixation/dwell baseline (Shafti et al. 2019): intent when gaze dwells on the object past a
threshold.

"On the object" is ratio >= `ratio_on` (1.0: gaze inside the circle around the box). The dwell
is the run of on-object samples that ends at the window's last sample. Blinks do not break it:
the windows hold the last gaze through invalid samples (windows.py, up to max_hold_s), so a
blink mid-dwell keeps the dwell going. p = min(1, 0.5 * dwell / threshold), so p > 0.5 exactly
when the dwell exceeds the threshold; a 1e-3 term in the last sample's ratio breaks ties
between objects that were not dwelt on.

`fit` picks the threshold on training windows (the one with the best accuracy on a grid), which
is this baseline's "training" in the evaluation protocols.
"""

from __future__ import annotations

import numpy as np

from ..gaze.features import RATIO_MAX
from . import DEFAULT_RATE_HZ, DEFAULT_WINDOW, DWELL_RATIO_ON, DWELL_THRESHOLD_S


class DwellClassifier:
    def __init__(self, threshold_s: float = DWELL_THRESHOLD_S, ratio_on: float = DWELL_RATIO_ON,
                 feature_rate_hz: float = DEFAULT_RATE_HZ, window: int = DEFAULT_WINDOW):
        if threshold_s <= 0:
            raise ValueError(f"dwell threshold_s must be > 0, got {threshold_s}")
        self.threshold_s = float(threshold_s)
        self.ratio_on = float(ratio_on)
        self.feature_rate_hz = float(feature_rate_hz)
        self.window = int(window)

    def dwell_s(self, windows: np.ndarray) -> np.ndarray:
        on = np.asarray(windows)[:, :, 2] >= self.ratio_on
        # Trailing run of True along time: index of the last False, counted from the end.
        rev = on[:, ::-1]
        first_off = np.where(rev.all(axis=1), on.shape[1], np.argmin(rev, axis=1))
        return first_off / self.feature_rate_hz

    def score(self, windows: np.ndarray) -> np.ndarray:
        windows = np.asarray(windows)
        if windows.shape[0] == 0:
            return np.zeros(0, np.float32)
        p = np.minimum(1.0, 0.5 * self.dwell_s(windows) / self.threshold_s)
        tie = np.clip(windows[:, -1, 2] / RATIO_MAX, 0.0, 1.0)
        return ((1 - 1e-3) * p + 1e-3 * tie).astype(np.float32)

    def fit(self, windows: np.ndarray, labels: np.ndarray, weights=None) -> dict:
        """`weights` per window (training.py: they undo the sub-sample's class balance)."""
        dwell = self.dwell_s(windows)
        labels = np.asarray(labels).astype(bool)
        w = np.ones(labels.size) if weights is None else np.asarray(weights, np.float64)
        max_s = self.window / self.feature_rate_hz
        grid = np.round(np.arange(1, self.window + 1) / self.feature_rate_hz, 6)
        grid = grid[grid < max_s]
        accs = [float(np.average((dwell > t) == labels, weights=w)) for t in grid]
        best = int(np.argmax(accs))
        self.threshold_s = float(grid[best])
        return {"threshold_s": self.threshold_s, "train_accuracy": accs[best]}

    def config(self) -> dict:
        return {"threshold_s": self.threshold_s, "ratio_on": self.ratio_on}
