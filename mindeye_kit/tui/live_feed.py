"""The hand-over of high-rate data from the session's thread to the UI's redraw timer.

The session may emit gaze at 120-200 Hz and objects at 30 Hz; posting each as a message
would flood the UI's queue. The worker writes the latest values here under a lock, and the
Live screen's timer reads them 15 times a second: the UI stays responsive whatever the rate.
"""

from __future__ import annotations

import threading
from collections import deque

import numpy as np

from ..types import GazeSample, IntentScore, SceneFrame, TrackedObject


class LiveFeed:
    def __init__(self, trail_s: float = 1.0):
        self._lock = threading.Lock()
        self.trail_ns = int(trail_s * 1e9)
        self._trail: deque[tuple[int, float, float]] = deque(maxlen=600)
        self._gaze: tuple[float, float] | None = None
        self._image: np.ndarray | None = None
        self._scene_size: tuple[int, int] | None = None
        self._objects: tuple[TrackedObject, ...] = ()
        self._scores: tuple[IntentScore, ...] = ()
        self.version = 0  # bumps on every write, so the timer redraws only on change

    def gaze(self, sample: GazeSample) -> None:
        with self._lock:
            if sample.valid:
                self._gaze = (sample.x, sample.y)
                self._trail.append((sample.t_ns, sample.x, sample.y))
            else:
                self._gaze = None
            if self._trail:
                cutoff = sample.t_ns - self.trail_ns
                while self._trail and self._trail[0][0] < cutoff:
                    self._trail.popleft()
            self.version += 1

    def frame(self, frame: SceneFrame) -> None:
        with self._lock:
            self._image = frame.image
            self._scene_size = (frame.width, frame.height)
            self.version += 1

    def objects(self, objects, scores) -> None:
        with self._lock:
            self._objects, self._scores = tuple(objects), tuple(scores)
            self.version += 1

    def snapshot(self) -> dict:
        with self._lock:
            return {
                "gaze": self._gaze,
                "trail": [(x, y) for _, x, y in self._trail],
                "image": self._image,
                "scene_size": self._scene_size,
                "objects": self._objects,
                "scores": self._scores,
                "version": self.version,
            }


def tap_session_stream(session, feed: LiveFeed) -> None:
    """Hand the session's gaze samples and scene frames to the feed as the session consumes
    them (its events carry neither)."""
    session.add_stream_listener(lambda event: (
        feed.gaze(event) if isinstance(event, GazeSample)
        else feed.frame(event) if isinstance(event, SceneFrame) else None))
