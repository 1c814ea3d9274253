"""`mindeye eval replay`: real recordings through the online path of a live session, to measure
what a gaze interface lives or dies by: it acts when the person means it (hits, lead) and does
not act when they only look (false detections per minute: the Midas touch).

Per recording and model, the recorded boxes go to `OnlineIntentScorer.update_objects` and the
recorded gaze to `push_gaze`, in time order, as `Session._perceive` feeds them; each sample's
scores go to `IntentTrigger.update`, as while observing. No simulator is involved.

- A detection is the moment an object joins the trigger's sequence (the session would now ask
  about it; its settle wait is not counted). The object is then forgotten by the trigger, so a
  next detection of it must gather its hold again.
- A hit: a labelled segment during which its object is detected, within [start, end].
- A false detection: a detection of an object outside every segment labelled with it.
- The lead: segment end minus the first detection of its object inside the segment.
- target top-1 (text and report only): at a segment's end, whether its object has the highest
  probability of the scorer's latest scores (the offline `target_top1`, online).

The scores are computed once per recording and model (one online pass, then one batched call of
the classifier: `_WindowCollector`); the threshold sweep re-runs only the trigger on them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import MindeyeError
from ..intent.online import OnlineIntentScorer, spec_of, tell_scene_size
from ..types import GazeSample, Recording, TrackedObject
from .trigger import IntentTrigger

SWEEP = tuple(round(float(t), 2) for t in np.arange(0.05, 0.96, 0.05))


class ReplayError(MindeyeError):
    """A dataset or recording cannot be replayed (no gaze, no objects, unknown model)."""


@dataclass
class ScoreStream:
    """One recording's scores as the session's trigger would get them: one entry per gaze
    sample that produced scores."""

    recording_id: str
    subject: str
    t_ns: np.ndarray  # (n,) gaze sample times with scores
    scores: list  # n dicts object id -> p
    labels: dict  # object id -> label
    segments: list  # (object id, start ns, end ns)
    minutes: float
    boxless_segments: int = 0  # segments whose object had no box at their end


@dataclass
class RecordingCount:
    recording_id: str
    subject: str
    minutes: float
    segments: int
    hits: int
    false: int
    leads_s: list = field(default_factory=list)
    top1: int = 0
    boxless_segments: int = 0


def usable(rec: Recording) -> str | None:
    """Why a recording cannot be replayed, or None."""
    if len(rec.gaze) == 0 or not rec.gaze.valid.any():
        return "has no valid gaze sample (every sample is off-surface, a blink or not worn)"
    if len(rec.objects) == 0 or not np.isfinite(rec.objects.box).all(axis=1).any():
        return ("has no object boxes (objects.csv missing or empty); give it boxes with "
                "`mindeye dataset detect` or a sim boxes file")
    return None


def _object_frames(rec: Recording):
    """(t_ns, [TrackedObject present then]) at every time an objects.csv row changes a box."""
    objects = rec.objects
    order = np.argsort(objects.t_ns, kind="stable")
    current: dict[int, TrackedObject] = {}
    times = objects.t_ns[order]
    bounds = np.flatnonzero(np.diff(times)) + 1
    for chunk in np.split(order, bounds):
        t = int(objects.t_ns[chunk[0]])
        for i in chunk:
            oid = int(objects.object_id[i])
            box = objects.box[i]
            if np.isfinite(box).all():
                current[oid] = TrackedObject(oid, str(objects.label[i]),
                                             tuple(float(v) for v in box),
                                             float(objects.score[i]), t)
            else:
                current.pop(oid, None)
        yield t, list(current.values())


class _WindowCollector:
    """Stands in for a classifier during the one online pass over a recording: it keeps every
    batch of candidate windows the scorer hands it and answers with placeholders (-1 - the
    window's index), so that the real classifiers then score all of a recording's windows in
    one call. The scorer picks candidates by mean ratio, never by score, so these are exactly
    the windows each classifier would have seen sample by sample; one network call per
    recording instead of one per grid sample is what makes a network's replay take seconds
    instead of minutes on a busy machine."""

    def __init__(self, spec):
        self.spec = spec
        self.feature_rate_hz = float(spec.rate_hz)
        self.window = int(spec.window)
        self.batches: list[np.ndarray] = []
        self.n = 0

    def score(self, windows: np.ndarray) -> np.ndarray:
        batch = np.array(windows, np.float32)  # a copy: the scorer's windows are views
        self.batches.append(batch)
        placeholders = -1.0 - np.arange(self.n, self.n + len(batch), dtype=np.float64)
        self.n += len(batch)
        return placeholders


def score_recording(rec: Recording, classifier) -> ScoreStream:
    """Replays `rec` through a fresh OnlineIntentScorer (as a session's observing does)."""
    return score_recording_all(rec, {"_": classifier})["_"]


def score_recording_all(rec: Recording, classifiers: dict) -> dict[str, ScoreStream]:
    """{name: ScoreStream}: one online pass per window spec, then each classifier scores that
    pass's windows in one batch (the same scores as calling it sample by sample)."""
    by_spec: dict = {}
    for name, clf in classifiers.items():
        by_spec.setdefault(spec_of(clf), []).append(name)
    streams = {}
    for spec, names in by_spec.items():
        replayed = online_windows(rec, spec)
        for name in names:
            streams[name] = replayed.stream(classifiers[name])
    return streams


@dataclass
class OnlineWindows:
    """One recording's online pass for one window spec: every candidate window the scorer
    scored, and per gaze sample which window (placeholder -1 - index) each object's score is."""

    rec: Recording
    t_ns: np.ndarray
    placeholders: list
    windows: np.ndarray  # (n, window, F)
    rest: list  # labels, segments, minutes, boxless
    _scored: tuple | None = field(default=None, repr=False)  # (classifier, its scores)

    def stream(self, classifier, transform=None) -> ScoreStream:
        """The ScoreStream `classifier` gives on this pass (`transform` maps its scores)."""
        tell_scene_size(classifier, self.rec.scene_size)  # as OnlineIntentScorer does
        if self._scored is not None and self._scored[0] is classifier:  # re-thresholded
            real = self._scored[1]
        else:
            real = (np.asarray(classifier.score(self.windows), np.float64)
                    if len(self.windows) else np.zeros(0))
            self._scored = (classifier, real)
        if transform is not None:
            real = transform(real)
        scores = [{oid: (float(real[int(-v) - 1]) if v < 0 else v) for oid, v in row.items()}
                  for row in self.placeholders]
        return ScoreStream(self.rec.recording_id, self.rec.subject, self.t_ns, scores,
                           *self.rest)


def online_windows(rec: Recording, spec) -> OnlineWindows:
    collector = _WindowCollector(spec)
    times, placeholders, rest = _online_pass(rec, collector)
    windows = (np.concatenate(collector.batches) if collector.batches
               else np.zeros((0, spec.window, spec.channels), np.float32))
    return OnlineWindows(rec, times, placeholders, windows, rest)


def offline_windows(rec: Recording, spec) -> OnlineWindows:
    """The same pass as `online_windows`, from the vectorised offline path (gaze.windows:
    the grid, the tracks, every candidate window at stride 1), which follows the online
    scorer's rules exactly (tests/intent/test_online.py) and is far cheaper where a scene
    has many objects (GAIPAT's 24 blocks). For measurements that replay a dataset many
    times (session/replay_loso.py); `eval replay` itself runs the online scorer."""
    from ..gaze.windows import recording_tracks, sliding_windows

    tracks = recording_tracks(rec, spec)
    ws = sliding_windows(tracks, spec, stride=1)
    present = tracks.run > 0  # (M, N): the scorer lists these objects, at p 0 unless scored
    rows = [dict.fromkeys(tracks.object_ids[present[:, k]].tolist(), 0.0)
            for k in range(tracks.n)]
    at = np.searchsorted(tracks.t_ns, ws.t_ns)
    for j, (k, oid) in enumerate(zip(at.tolist(), ws.object_id.tolist())):
        rows[k][oid] = -1.0 - j
    g = rec.gaze.t_ns
    k_of = np.searchsorted(tracks.t_ns, g, side="right") - 1
    keep = (k_of >= 0) & np.asarray([bool(rows[k]) if k >= 0 else False
                                      for k in k_of.tolist()], bool)
    placeholders = [rows[k] for k in k_of[keep].tolist()]
    return OnlineWindows(rec, g[keep].astype(np.int64), placeholders, ws.windows,
                         _context(rec))


def _online_pass(rec: Recording, classifier):
    """(times, per-sample scores, [labels, segments, minutes, boxless]) of one replay."""
    scorer = OnlineIntentScorer(classifier, scene_size=rec.scene_size)
    frames = list(_object_frames(rec))
    g = rec.gaze
    times, scores = [], []
    f = 0
    xs, ys, worn = g.x.tolist(), g.y.tolist(), g.worn.tolist()
    for t, x, y, w in zip(g.t_ns.tolist(), xs, ys, worn):
        while f < len(frames) and frames[f][0] <= t:
            scorer.update_objects(frames[f][1], t_ns=frames[f][0])
            f += 1
        out = scorer.push_gaze(GazeSample(t, x, y, bool(w)))
        if out:  # the session's trigger sees only samples with scores
            times.append(t)
            scores.append(out)
    return np.asarray(times, np.int64), scores, _context(rec)


def _context(rec: Recording) -> list:
    """[labels, segments, minutes, boxless segments]: what a ScoreStream keeps beside scores."""
    labels = {int(o): str(lab) for o, lab in zip(rec.objects.object_id, rec.objects.label)}
    segments = [(int(s.object_id), int(s.start_ns), int(s.end_ns)) for s in rec.intents]
    boxless = sum(1 for oid, _s, end in segments if not _has_box(rec, oid, end))
    g = rec.gaze
    minutes = float(g.t_ns[-1] - g.t_ns[0]) / 60e9 if len(g) > 1 else 0.0
    return [labels, segments, minutes, boxless]


def _has_box(rec: Recording, object_id: int, t_ns: int) -> bool:
    rows = np.flatnonzero((rec.objects.object_id == object_id) & (rec.objects.t_ns <= t_ns))
    return bool(rows.size) and bool(np.isfinite(rec.objects.box[rows[-1]]).all())


def detections(stream: ScoreStream, threshold: float, hold_s: float) -> list[tuple[int, int]]:
    """(t_ns, object id) of every join of the session's trigger, each object forgotten after."""
    trigger = IntentTrigger(threshold=threshold, hold_s=hold_s)
    found = []
    for t, scores in zip(stream.t_ns.tolist(), stream.scores):
        trigger.update(t, scores, stream.labels)
        for member in list(trigger.sequence):
            found.append((member.joined_ns, member.object_id))
            trigger.forget(member.object_id)
    return found


def count(stream: ScoreStream, found: list[tuple[int, int]]) -> RecordingCount:
    """Hits, leads and false detections of one recording's detections."""
    by_object: dict[int, list[int]] = {}
    for t, oid in found:
        by_object.setdefault(oid, []).append(t)
    hits, leads = 0, []
    for oid, start, end in stream.segments:
        inside = [t for t in by_object.get(oid, []) if start <= t <= end]
        if inside:
            hits += 1
            leads.append((end - min(inside)) / 1e9)
    false = sum(1 for t, oid in found
                if not any(o == oid and s <= t <= e for o, s, e in stream.segments))
    return RecordingCount(stream.recording_id, stream.subject, stream.minutes,
                          len(stream.segments), hits, false, leads, _top1(stream),
                          stream.boxless_segments)


def _top1(stream: ScoreStream) -> int:
    hits = 0
    for oid, _start, end in stream.segments:
        i = int(np.searchsorted(stream.t_ns, end, side="right")) - 1
        if i < 0:
            continue
        scores = stream.scores[i]
        best = max(scores.items(), key=lambda kv: (kv[1], -kv[0]), default=(None, 0.0))
        hits += int(best[0] == oid and best[1] > 0)
    return hits


def totals(counts: list[RecordingCount]) -> dict:
    """The issue's per-model keys (and target top-1, for the text and the report)."""
    segments = sum(c.segments for c in counts)
    minutes = sum(c.minutes for c in counts)
    leads = [lead for c in counts for lead in c.leads_s]
    return {"hit_rate": sum(c.hits for c in counts) / segments if segments else None,
            "false_triggers_per_min": (sum(c.false for c in counts) / minutes
                                       if minutes else None),
            "lead_s_median": float(np.median(leads)) if leads else None,
            "segments": segments, "minutes": round(minutes, 3),
            "target_top1": sum(c.top1 for c in counts) / segments if segments else None}


JSON_KEYS = ("hit_rate", "false_triggers_per_min", "lead_s_median", "segments", "minutes")


@dataclass(frozen=True)
class ReplayUnit:
    """One model on one recording: a unit any worker can run on its own."""

    model: str
    index: int
    recording_id: str

    def __str__(self) -> str:
        return f"{self.recording_id} ({self.model})"


@dataclass
class ReplayBench:
    """What every unit shares, sent to each worker once."""

    recordings: list
    classifiers: dict
    threshold: float
    hold_s: float
    sweep: tuple


def replay_unit(bench: ReplayBench, unit: ReplayUnit):
    """(the count at the threshold, the counts at every threshold of the sweep)."""
    stream = score_recording(bench.recordings[unit.index], bench.classifiers[unit.model])
    return (count(stream, detections(stream, bench.threshold, bench.hold_s)),
            [count(stream, detections(stream, thr, bench.hold_s)) for thr in bench.sweep])


def evaluate_replay(recordings: list[Recording], classifiers: dict, *, threshold: float,
                    hold_s: float, sweep=SWEEP, progress: bool = True, workers=None) -> dict:
    """{"models": {name: totals}, "sweep": {name: [[thr, hit, false/min], ...]},
    "recordings": {name: [RecordingCount...]}, "skipped": [(id, why)]}. The units (model x
    recording) run on `workers` (parallel.Workers; default: in this process)."""
    from functools import partial

    from ..parallel import Workers, run_units

    skipped = [(r.recording_id or str(r.path), why) for r in recordings
               if (why := usable(r)) is not None]
    keep = [r for r in recordings if usable(r) is None]
    if not keep:
        first = skipped[0] if skipped else ("the dataset", "holds no recordings")
        raise ReplayError(f"nothing to replay: {first[0]} {first[1]}"
                          + (f" (and {len(skipped) - 1} more)" if len(skipped) > 1 else ""))
    units = [ReplayUnit(name, i, r.recording_id or str(r.path))
             for name in classifiers for i, r in enumerate(keep)]
    setup = partial(ReplayBench, keep, classifiers, threshold, hold_s, tuple(sweep))
    done = run_units(units, replay_unit, setup=setup, workers=workers or Workers(),
                     desc="replay", unit="rec", progress=progress)
    result: dict = {"models": {}, "sweep": {}, "recordings": {}, "skipped": skipped}
    for name in classifiers:
        mine = [d for u, d in zip(units, done) if u.model == name]
        at = [d[0] for d in mine]
        result["models"][name] = totals(at)
        result["recordings"][name] = at
        curve = []
        for k, thr in enumerate(sweep):
            row = totals([d[1][k] for d in mine])
            curve.append([thr, row["hit_rate"], row["false_triggers_per_min"]])
        result["sweep"][name] = curve
    return result


def as_json(result: dict) -> dict:
    """Exactly the issue's JSON: models (its five keys) and sweep."""
    return {"models": {m: {k: _finite(v[k]) for k in JSON_KEYS}
                       for m, v in result["models"].items()},
            "sweep": {m: [[t, _finite(h), _finite(f)] for t, h, f in rows]
                      for m, rows in result["sweep"].items()}}


def _finite(v):
    return None if v is None or (isinstance(v, float) and math.isnan(v)) else v
