"""Run an event detector over a recording and keep what it found beside the recording.

- `fixations.csv` and `saccades.csv`: the format's interval files (start, end, duration), with
  the fixation's mean position (`fixation x/y [px]`, Pupil Cloud's names) and the saccade's
  amplitude in px, so tools that read a tracker's own fixations read these the same way.
- `events.csv`: every event the detector found, post-saccadic oscillations and pursuit
  included (no file of their own in the format), as intervals with the annotator
  `detector:<name>`. Rows of other annotators (hand coding, the tracker's events) are kept;
  rows of an earlier run of the same detector are replaced.

An existing fixations.csv or saccades.csv (a tracker's own, say) is replaced only with
`overwrite`, and is kept as `<name>.bak` then.
"""

from __future__ import annotations

import os
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..errors import MindeyeError, RecordingError
from ..protocols import ReportsChoice
from ..recording import format as fmt
from ..recording.csvio import write_csv
from ..recording.reader import read_recording
from ..recording.writer import write_events
from ..types import Recording, RecordingEvent

SACCADES = "saccades.csv"
OUTPUTS = (fmt.FIXATIONS, SACCADES)


def check_outputs(folder: Path, *, overwrite: bool) -> None:
    """Refuse before any detector runs when an output exists and overwrite is not given."""
    existing = [name for name in OUTPUTS if (folder / name).exists()]
    if existing and not overwrite:
        raise RecordingError(f"{folder / existing[0]}: already exists; pass --overwrite to "
                             f"replace it (the old file is kept as {existing[0]}.bak)")


def run_detector(detector, name: str, rec: Recording) -> list[RecordingEvent]:
    """The detector's events; a plugin's failure becomes one line naming it and the recording."""
    try:
        return list(detector.detect(rec))
    except MindeyeError:
        raise
    except Exception as exc:  # noqa: BLE001 - a plugin's bug must not be a traceback
        raise MindeyeError(f"{rec.path or rec.recording_id}: event detector {name!r} failed: "
                           f"{type(exc).__name__}: {exc}") from exc


def detect_events(folder, detector, name: str, *, overwrite: bool = False) -> dict:
    """Detect, write the three files, and return a summary of what was found."""
    folder = Path(folder)
    check_outputs(folder, overwrite=overwrite)
    rec = read_recording(folder)
    annotator = f"detector:{name}"
    found = [replace(ev, annotator=annotator) for ev in run_detector(detector, name, rec)]
    for output in OUTPUTS:
        if (folder / output).exists():
            os.replace(folder / output, folder / f"{output}.bak")
    _write_fixations(folder / fmt.FIXATIONS, rec, [ev for ev in found if ev.name == "fixation"])
    _write_saccades(folder / SACCADES, rec, [ev for ev in found if ev.name == "saccade"])
    kept = [ev for ev in rec.events if ev.annotator != annotator]
    write_events(folder, kept + found)
    counts = {cls: sum(ev.name == cls for ev in found) for cls in detector.classes}
    summary = {"recording": str(folder), "detector": name, "events": counts,
               "written": [fmt.FIXATIONS, SACCADES, fmt.EVENTS]}
    if isinstance(detector, ReportsChoice):
        summary["chosen"] = detector.chosen(rec)
    return summary


def _inside(rec: Recording, ev: RecordingEvent) -> np.ndarray:
    t = rec.gaze.t_ns
    lo, hi = np.searchsorted(t, ev.timestamp_ns), np.searchsorted(t, ev.end_ns, side="right")
    idx = np.arange(lo, hi)
    return idx[rec.gaze.valid[idx]]


def _intervals(events: list[RecordingEvent]) -> dict[str, np.ndarray]:
    start = np.array([ev.timestamp_ns for ev in events], dtype=np.int64)
    end = np.array([ev.end_ns for ev in events], dtype=np.int64)
    return {fmt.START: start, fmt.END: end, "duration [ms]": (end - start) // 1_000_000}


def _write_fixations(path: Path, rec: Recording, events: list[RecordingEvent]) -> None:
    x, y = [], []
    for ev in events:
        idx = _inside(rec, ev)
        x.append(float(np.mean(rec.gaze.x[idx])) if idx.size else np.nan)
        y.append(float(np.mean(rec.gaze.y[idx])) if idx.size else np.nan)
    write_csv(path, {**_intervals(events), "fixation x [px]": np.array(x, dtype=np.float64),
                     "fixation y [px]": np.array(y, dtype=np.float64)})


def _write_saccades(path: Path, rec: Recording, events: list[RecordingEvent]) -> None:
    amplitude = []
    for ev in events:
        idx = _inside(rec, ev)
        amplitude.append(float(np.hypot(rec.gaze.x[idx[-1]] - rec.gaze.x[idx[0]],
                                        rec.gaze.y[idx[-1]] - rec.gaze.y[idx[0]]))
                         if idx.size else np.nan)
    write_csv(path, {**_intervals(events), "amplitude [px]": np.array(amplitude, np.float64)})
