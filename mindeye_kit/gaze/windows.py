"""From a recording to model inputs: gaze on the model's time grid, per-object feature tracks,
sliding windows of `window` samples, labels from intents.csv, and candidate objects.

The rules, shared exactly by the offline path (here) and the online scorer
(`mindeye_kit.intent.online`), so that both give the same probabilities:

- **Grid.** t_k = t_0 + round(k * 1e9 / rate_hz) ns, t_0 the first gaze sample, up to the last.
  Gaze at t_k is the raw sample at t_k if there is one, else linear interpolation between the
  raw samples either side, valid only if both are valid and no more than `max_gap_s` apart.
  Failing that, it is the latest valid raw sample since the previous grid time, if any: a
  tracker that loses most samples (GAIPAT's table gaze: 1 to 14 valid a second) would
  otherwise lose every isolated valid sample, since neither neighbour interpolates it.
  (Hand-written rather than `mindeye_kit.gaze.resample` because the online scorer must
  reproduce it sample by sample.)
- **Blinks.** Invalid gaze holds the last valid grid gaze for up to `max_hold_s` (blinks last
  100-400 ms), so a blink does not break a dwell; past that the row is "no gaze": [0, 0, 0].
- **Objects.** An object's box at t_k is its last objects.csv row at or before t_k; an empty box
  means gone. A window exists for an object only if its box is present at all `window` samples.
- **Labels.** A window is "intent" if its last sample lies inside [start, end] of an intent
  segment on that object.
- **Candidates.** At each window end only the `max_candidates` objects with the highest mean
  ratio over the window (gaze closest to them, relative to their size) are scored; ties go to
  the lower object id. The others get probability 0. This keeps a 24-block GAIPAT table from
  producing 24x trivial negatives, and it is applied identically to every model, in training,
  evaluation and live.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..types import Recording
from .features import feature_count, object_features

NS = 1_000_000_000


@dataclass(frozen=True)
class WindowSpec:
    rate_hz: float = 30.0
    window: int = 30
    max_candidates: int = 6
    max_gap_s: float = 0.25
    max_hold_s: float = 0.5
    features: str = "paper"  # a key of gaze.features.FEATURE_SETS

    def __post_init__(self):
        feature_count(self.features)  # an unknown feature set fails here, by name

    @property
    def channels(self) -> int:
        return feature_count(self.features)

    def to_dict(self) -> dict:
        return {"rate_hz": self.rate_hz, "window": self.window,
                "max_candidates": self.max_candidates, "max_gap_s": self.max_gap_s,
                "max_hold_s": self.max_hold_s, "features": self.features}


def grid_time(t0: int, k, rate_hz: float):
    """t_k in ns (int64 array for an array k, int for an int k); the one formula both paths use."""
    step = NS / rate_hz
    if isinstance(k, np.ndarray):
        return t0 + np.floor(k * step + 0.5).astype(np.int64)
    return t0 + int(np.floor(float(k) * step + 0.5))


def resample_to_grid(t_ns: np.ndarray, x: np.ndarray, y: np.ndarray, valid: np.ndarray,
                     spec: WindowSpec) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Grid times, held gaze x/y (px) and whether there is gaze at each grid sample."""
    t_ns = np.asarray(t_ns, dtype=np.int64)
    if t_ns.size == 0:
        empty = np.zeros(0)
        return np.zeros(0, np.int64), empty, empty, np.zeros(0, bool)
    x = np.asarray(x, np.float64)
    y = np.asarray(y, np.float64)
    valid = np.asarray(valid, bool) & np.isfinite(x) & np.isfinite(y)
    t0 = int(t_ns[0])
    n = int(np.floor((int(t_ns[-1]) - t0) * spec.rate_hz / NS)) + 2
    tg = grid_time(t0, np.arange(n, dtype=np.float64), spec.rate_hz)
    tg = tg[tg <= t_ns[-1]]
    j = np.searchsorted(t_ns, tg, side="right") - 1
    jn = np.minimum(j + 1, t_ns.size - 1)
    exact = t_ns[j] == tg
    gap = t_ns[jn] - t_ns[j]
    with np.errstate(invalid="ignore", divide="ignore"):
        w = (tg - t_ns[j]).astype(np.float64) / gap.astype(np.float64)
        xi = x[j] + w * (x[jn] - x[j])
        yi = y[j] + w * (y[jn] - y[j])
    max_gap = int(spec.max_gap_s * NS)
    ok = np.where(exact, valid[j], valid[j] & valid[jn] & (gap <= max_gap))
    gx = np.where(exact, x[j], xi)
    gy = np.where(exact, y[j], yi)
    # Else the latest valid raw sample in (t_{k-1}, t_k].
    latest_valid = np.maximum.accumulate(np.where(valid, np.arange(t_ns.size), -1))[j]
    lv = np.maximum(latest_valid, 0)
    previous_grid = np.concatenate([[np.iinfo(np.int64).min], tg[:-1]])
    fallback = ~ok & (latest_valid >= 0) & (t_ns[lv] > previous_grid)
    gx = np.where(fallback, x[lv], gx)
    gy = np.where(fallback, y[lv], gy)
    ok |= fallback
    # Hold the last valid grid gaze through short losses (blinks).
    idx = np.arange(tg.size)
    last = np.maximum.accumulate(np.where(ok, idx, -1))
    has = last >= 0
    safe = np.maximum(last, 0)
    has &= (tg - tg[safe]) <= int(spec.max_hold_s * NS)
    hx = np.where(has, gx[safe], np.nan)
    hy = np.where(has, gy[safe], np.nan)
    return tg, hx, hy, has


def features_at(hx, hy, has_gaze, boxes, scene_size, feature_set: str = "paper") -> np.ndarray:
    """float32 feature rows; all zeros where there is no gaze (both paths call this)."""
    f = object_features(hx, hy, boxes, scene_size, feature_set)
    f[~np.asarray(has_gaze, bool)] = 0.0
    return f.astype(np.float32)


def boxes_on_grid(objects, object_id: int, tg: np.ndarray) -> np.ndarray:
    """(N, 4) box of one object at each grid time; NaN where absent or gone."""
    rows = np.flatnonzero(objects.object_id == object_id)
    order = np.argsort(objects.t_ns[rows], kind="stable")
    rows = rows[order]
    t_rows = objects.t_ns[rows]
    i = np.searchsorted(t_rows, tg, side="right") - 1
    out = np.full((tg.size, 4), np.nan)
    has = i >= 0
    out[has] = objects.box[rows[i[has]]]
    return out


def run_lengths(present: np.ndarray) -> np.ndarray:
    """Number of consecutive True values ending at each position, along the last axis."""
    n = present.shape[-1]
    idx = np.broadcast_to(np.arange(n), present.shape)
    last_bad = np.maximum.accumulate(np.where(present, -1, idx), axis=-1)
    return (idx - last_bad).astype(np.int32)


@dataclass
class RecordingTracks:
    """Per-object feature tracks of one recording on the model's grid."""

    recording_id: str
    subject: str
    t_ns: np.ndarray  # (N,)
    object_ids: np.ndarray  # (M,) ascending
    features: np.ndarray  # (M, N, F) float32, F = spec.channels
    run: np.ndarray  # (M, N) consecutive samples with the box present
    labels: np.ndarray  # (M, N) bool
    segment_end: np.ndarray  # (M, N) int64: end of the intent segment there, else 0
    segments: list = field(default_factory=list)  # (object_id, start_ns, end_ns)

    @property
    def n(self) -> int:
        return int(self.t_ns.size)


def recording_tracks(rec: Recording, spec: WindowSpec) -> RecordingTracks:
    g = rec.gaze
    tg, hx, hy, has = resample_to_grid(g.t_ns, g.x, g.y, g.valid, spec)
    ids = np.unique(np.asarray(rec.objects.object_id, np.int64))
    m, n = ids.size, tg.size
    feats = np.zeros((m, n, spec.channels), np.float32)
    present = np.zeros((m, n), bool)
    labels = np.zeros((m, n), bool)
    segment_end = np.zeros((m, n), np.int64)
    for i, oid in enumerate(ids):
        boxes = boxes_on_grid(rec.objects, int(oid), tg)
        present[i] = np.isfinite(boxes).all(axis=1)
        if present[i].any():
            p = present[i]
            feats[i, p] = features_at(hx[p], hy[p], has[p], boxes[p], rec.scene_size,
                                      spec.features)
    segments = []
    for seg in rec.intents:
        where = np.flatnonzero(ids == seg.object_id)
        segments.append((int(seg.object_id), int(seg.start_ns), int(seg.end_ns)))
        if where.size == 0:
            continue
        lo = np.searchsorted(tg, seg.start_ns, side="left")
        hi = np.searchsorted(tg, seg.end_ns, side="right")
        labels[where[0], lo:hi] = True
        segment_end[where[0], lo:hi] = np.maximum(segment_end[where[0], lo:hi], seg.end_ns)
    return RecordingTracks(rec.recording_id, rec.subject, tg, ids, feats,
                           run_lengths(present), labels, segment_end, segments)


def window_mean_ratio(windows: np.ndarray) -> np.ndarray:
    """The candidate score of (n, window, F) windows; both paths use this exact reduction."""
    return np.ascontiguousarray(windows[:, :, 2], dtype=np.float64).sum(axis=1)


def rank_candidates(scores: np.ndarray, max_candidates: int) -> np.ndarray:
    """Indices of the top candidates; inputs are ordered by object id, so ties go to lower ids."""
    order = np.argsort(-scores, kind="stable")
    return order[:max_candidates]


@dataclass
class WindowSet:
    """Windows of candidate objects, with labels and where they come from."""

    windows: np.ndarray  # (n, window, F) float32
    labels: np.ndarray  # (n,) uint8
    object_id: np.ndarray  # (n,) int64
    t_ns: np.ndarray  # (n,) window end
    recording: np.ndarray  # (n,) index into recording_ids
    recording_ids: list[str] = field(default_factory=list)
    # (n,) end of the intent segment an intent window lies in, else 0; None when not known
    segment_end_ns: np.ndarray | None = None

    def __len__(self) -> int:
        return int(self.labels.size)

    @classmethod
    def concat(cls, sets: list["WindowSet"]) -> "WindowSet":
        ids: list[str] = []
        parts = []
        for s in sets:
            parts.append(s.recording + len(ids))
            ids.extend(s.recording_ids)
        if not sets:
            return cls(np.zeros((0, 1, 3), np.float32), np.zeros(0, np.uint8),
                       np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0, np.int64), [])
        ends = [s.segment_end_ns for s in sets]
        return cls(np.concatenate([s.windows for s in sets]),
                   np.concatenate([s.labels for s in sets]),
                   np.concatenate([s.object_id for s in sets]),
                   np.concatenate([s.t_ns for s in sets]),
                   np.concatenate(parts), ids,
                   None if any(e is None for e in ends) else np.concatenate(ends))

    def subset(self, idx: np.ndarray) -> "WindowSet":
        return WindowSet(self.windows[idx], self.labels[idx], self.object_id[idx],
                         self.t_ns[idx], self.recording[idx], self.recording_ids,
                         None if self.segment_end_ns is None else self.segment_end_ns[idx])


def candidates_at(tracks: RecordingTracks, k: int, spec: WindowSpec):
    """(object indices, windows) of the candidates at grid index k (maybe none)."""
    sw = spec.window
    if k < sw - 1:
        return np.zeros(0, np.int64), np.zeros((0, sw, spec.channels), np.float32)
    ok = np.flatnonzero(tracks.run[:, k] >= sw)
    if ok.size == 0:
        return ok, np.zeros((0, sw, spec.channels), np.float32)
    wins = tracks.features[ok, k - sw + 1:k + 1]
    top = rank_candidates(window_mean_ratio(wins), spec.max_candidates)
    return ok[top], wins[top]


def sliding_windows(tracks: RecordingTracks, spec: WindowSpec, stride: int = 3,
                    rec_index: int = 0) -> WindowSet:
    """Candidate windows ending every `stride` grid samples (vectorised over ends)."""
    sw, kmax = spec.window, spec.max_candidates
    m, n = tracks.run.shape
    ends = np.arange(sw - 1, n, max(1, int(stride)))
    empty = WindowSet(np.zeros((0, sw, spec.channels), np.float32), np.zeros(0, np.uint8),
                      np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0, np.int64),
                      [tracks.recording_id], np.zeros(0, np.int64))
    if m == 0 or ends.size == 0:
        return empty
    valid = tracks.run[:, ends] >= sw  # (M, E)
    oi, ei = np.nonzero(valid)
    if oi.size == 0:
        return empty
    view = np.lib.stride_tricks.sliding_window_view(tracks.features, sw, axis=1)  # (M, N-sw+1, F, sw)
    wins = np.ascontiguousarray(view[oi, ends[ei] - sw + 1].transpose(0, 2, 1))
    score = np.full(valid.shape, -np.inf)
    score[oi, ei] = window_mean_ratio(wins)
    order = np.argsort(-score, axis=0, kind="stable")  # per end, best object first
    rank = np.empty_like(order)
    np.put_along_axis(rank, order, np.arange(m)[:, None].repeat(ends.size, 1), axis=0)
    keep = rank[oi, ei] < kmax
    oi, ei, wins = oi[keep], ei[keep], wins[keep]
    # Row order: by end, then by rank, as the online scorer emits them.
    sort = np.lexsort((rank[oi, ei], ei))
    oi, ei, wins = oi[sort], ei[sort], wins[sort]
    k = ends[ei]
    return WindowSet(wins, tracks.labels[oi, k].astype(np.uint8), tracks.object_ids[oi],
                     tracks.t_ns[k], np.full(oi.size, rec_index, np.int64), [tracks.recording_id],
                     tracks.segment_end[oi, k])


@dataclass
class SegmentQuery:
    """For target_top1: the candidates at the end of one labelled intent segment."""

    recording_id: str
    target_id: int
    object_ids: np.ndarray
    windows: np.ndarray


def segment_queries(tracks: RecordingTracks, spec: WindowSpec) -> list[SegmentQuery]:
    queries = []
    for oid, _start, end in tracks.segments:
        k = int(np.searchsorted(tracks.t_ns, end, side="right")) - 1
        if k < 0:
            continue
        idx, wins = candidates_at(tracks, k, spec)
        queries.append(SegmentQuery(tracks.recording_id, oid, tracks.object_ids[idx], wins))
    return queries
