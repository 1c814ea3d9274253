"""The reader's decisions that the other reader tests leave open (issue #22: each closes a
mutant that survived them). A refusal is checked with its file, line, column and whole
message, as `mindeye dataset validate` lists it and `read_recording` raises it; a reading with
its exact values. `load` on a collecting log returns no recording when info.json or gaze.csv
is refused: `mindeye annotate` relies on that to say there is nothing to annotate."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from mindeye_kit.recording import RecordingWarning, read_recording, validate_recording
from mindeye_kit.recording.problems import ProblemLog
from mindeye_kit.recording.reader import load

from .test_refusals import (
    GAZE, INFO, INTERVALS, NEEDS, OBJECTS, folder_with, only_problem, sub,
)

SCORED = OBJECTS.rstrip("\n") + ",score\n"
INTENTS = "object id,start timestamp [ns],end timestamp [ns]\n"


def problems(folder):
    """(file name, severity, line, column, message) of every problem validate finds."""
    return [(p.file.rsplit("/", 1)[-1], p.severity, p.line, p.column, p.message)
            for p in validate_recording(folder)]


def quietly(folder):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RecordingWarning)
        return read_recording(folder)


# --- info.json ---------------------------------------------------------------------------


@pytest.mark.parametrize("text, line, message", [
    (b'{"format": "\xff"}', None, "byte 12 is not UTF-8 text; re-save it as UTF-8"),
    (b" \n\t", None, f"the file is empty; it needs the keys {NEEDS}"),
    (b'{"format": "mindeye-recording", "version": 1,\n "x": }', 2,
     "not valid JSON (Expecting value at column 7)"),
    (b"[" * 65 + b"]" * 65, None, "not a usable info.json (JSON nested deeper than 64 levels); "
                                  "it holds a few keys with short values"),
], ids=["not-utf8", "blank", "bad-json", "too-deep"])
def test_an_unreadable_info_json_is_refused_with_its_reason(tmp_path, text, line, message):
    folder = folder_with(tmp_path)
    (folder / "info.json").write_bytes(text)
    assert only_problem(folder) == ("info.json", "error", line, None, message)


def test_a_folder_without_info_json_is_not_a_recording(tmp_path):
    folder = folder_with(tmp_path)
    (folder / "info.json").unlink()
    assert only_problem(folder) == (
        "info.json", "error", None, None, "missing: this folder is not a format-v1 recording; "
        "convert a tracker export with `mindeye dataset import SRC OUT`")


@pytest.mark.parametrize("value", [0, -5, True, 10.5])
def test_a_scene_size_refusal_says_what_it_must_be(tmp_path, value):
    folder = folder_with(tmp_path, info={**INFO, "scene_height": value})
    assert only_problem(folder) == ("info.json", "error", None, "scene_height",
                                    f"is {value!r}; it must be a positive whole number of pixels")


@pytest.mark.parametrize("change", [
    {"format": "pupil"}, {"version": 2}, {"version": "1"}, {"recording_id": 5},
    {"scene_width": 0}, {"scene_height": True}, {"subject": None}],
    ids=["format", "version", "version-text", "id", "width", "height", "missing"])
def test_a_refused_info_json_gives_no_recording(tmp_path, change):
    info = {k: v for k, v in {**INFO, **change}.items() if v is not None}
    folder = folder_with(tmp_path, info=info)
    log = ProblemLog(strict=False)
    assert load(folder, log) is None
    assert [(p.file.rsplit("/", 1)[-1], p.severity) for p in log.problems] == [
        ("info.json", "error")]


def test_a_good_folder_gives_a_recording_and_no_gaze_gives_none(tmp_path):
    folder = folder_with(tmp_path)
    log = ProblemLog(strict=False)
    rec = load(folder, log)
    assert log.problems == [] and rec.gaze.t_ns.tolist() == [1000, 2000]
    (folder / "gaze.csv").write_text(GAZE.splitlines()[0] + "\n")
    log = ProblemLog(strict=False)
    assert load(folder, log) is None
    assert [p.message for p in log.problems] == [
        "has a header but no samples; record or import some gaze"]


# --- what load puts beside the tables ----------------------------------------------------


def test_the_scene_video_the_path_and_absent_files(tmp_path):
    folder = folder_with(tmp_path, fixations=f"fixation id,{INTERVALS}\n7,1000,1500\n")
    (folder / "scene.mp4").write_bytes(b"")
    (folder / "notes.txt").write_text("not a video")
    rec = read_recording(folder)
    assert rec.video_path == str(folder / "scene.mp4") and rec.path == str(folder)
    assert rec.fixations.tolist() == [[1000, 1500]]
    assert rec.fixation_columns["fixation id"].tolist() == ["7"]
    assert len(rec.objects) == 0 and rec.objects.box.shape == (0, 4)  # no objects.csv
    assert (rec.intents, rec.events, rec.blinks, rec.blink_columns, rec.world_t_ns,
            rec.scene_image_path) == ([], [], None, None, None, None)
    (folder / "scene.mp4").unlink()
    assert read_recording(folder).video_path is None


def test_the_scene_image_is_the_recordings_own_file(tmp_path):
    for i, (name, present, found) in enumerate([
            ("reference.jpeg", True, True),
            ("../elsewhere/reference.jpeg", True, True),  # only the folder's own file
            ("reference.jpeg", False, False), ("", True, False), (5, True, False)]):
        folder = folder_with(sub(tmp_path, str(i)), info={**INFO, "scene_image": name})
        if present:
            (folder / "reference.jpeg").write_bytes(b"\xff\xd8\xff")
        got = read_recording(folder).scene_image_path
        assert got == (str(folder / "reference.jpeg") if found else None), (name, present)


def test_gaze_off_the_scene_and_rows_outside_the_gaze_span_are_checked_on_load(tmp_path):
    far = "timestamp [ns],gaze x [px],gaze y [px],worn\n1000,1,2,1\n2000,5000,4,1\n"
    folder = folder_with(sub(tmp_path, "far"), gaze=far)
    assert problems(folder) == [(
        "gaze.csv", "warning", None, None, "1 sample(s) lie more than 10 scene sizes off the "
        "100x100 scene (first at timestamp 2000 ns); they are read as invalid gaze")]
    assert quietly(folder).gaze.valid.tolist() == [True, False]
    span = "the gaze runs from 1000 to 2000 ns); check the timestamps' clock and unit"
    late = folder_with(sub(tmp_path, "objects"),
                       objects=OBJECTS + "5000000000,1,cup,1,1,2,2\n")
    assert only_problem(late) == ("objects.csv", "error", None, "timestamp [ns]",
                                  f"1 row(s) lie outside the gaze span (first at 5000000000 "
                                  f"ns; {span}")
    intent = folder_with(sub(tmp_path, "intents"), intents=INTENTS + "1,5000000000,5000000001\n")
    assert only_problem(intent) == ("intents.csv", "error", None, "start timestamp [ns]",
                                    f"1 segment(s) lie outside the gaze span (first "
                                    f"5000000000..5000000001 ns; {span}")


# --- gaze.csv ----------------------------------------------------------------------------


def test_a_missing_or_empty_gaze_file_and_a_single_sample(tmp_path):
    folder = folder_with(sub(tmp_path, "missing"))
    (folder / "gaze.csv").unlink()
    assert only_problem(folder) == (
        "gaze.csv", "error", None, None, "missing: a recording needs gaze.csv with the "
        "columns 'timestamp [ns]', 'gaze x [px]', 'gaze y [px]', 'worn'")
    header = GAZE.splitlines()[0] + "\n"
    empty = folder_with(sub(tmp_path, "header"), gaze=header)
    assert only_problem(empty) == ("gaze.csv", "error", None, None,
                                   "has a header but no samples; record or import some gaze")
    one = folder_with(sub(tmp_path, "one"), gaze=header + "1000,1.5,2.25,0\n")
    gaze = read_recording(one).gaze
    assert (gaze.t_ns.tolist(), gaze.x.tolist(), gaze.y.tolist(), gaze.worn.tolist()) == (
        [1000], [1.5], [2.25], [False])


CUP = OBJECTS + "1000,1,cup,1,1,2,2\n"
GAZE_HEADER = GAZE.splitlines()[0] + "\n"


@pytest.mark.parametrize("files, name, column, severity, summary", [
    ({"gaze": GAZE_HEADER + "".join(f"{1000 * (k + 1)},{k},,1\n" for k in range(7))},
     "gaze", None, "warning", "and 2 more lines: with only one of x and y"),
    ({"gaze": GAZE_HEADER + "1000,1,1,1\n" * 7},
     "gaze", "timestamp [ns]", "error", "and 1 more lines: timestamps out of order or repeated"),
    ({"objects": OBJECTS + "1000,1,cup,1,1,,2\n" * 6},
     "objects", None, "error", "and 1 more lines: with a partial box"),
    ({"objects": OBJECTS + "1000,1,cup,5,1,2,2\n" * 6},
     "objects", None, "error", "and 1 more lines: with min above max"),
    ({"objects": CUP, "intents": INTENTS + "1,1500,1000\n" * 6},
     "intents", "end timestamp [ns]", "error", "and 1 more lines: ending before they start"),
    ({"objects": CUP, "intents": INTENTS + "3,1000,1500\n" * 6},
     "intents", "object id", "warning", "and 1 more lines: naming objects not in objects.csv"),
], ids=["half-gaze", "gaze-order", "partial", "inverted", "backwards", "unknown"])
def test_past_five_lines_a_problem_is_counted_in_one_line_naming_it(tmp_path, files, name,
                                                                     column, severity, summary):
    """A million bad rows must not become a million-line report: five, then a count."""
    found = [p for p in problems(folder_with(tmp_path, **files)) if p[0] == f"{name}.csv"]
    assert len(found) == 6 and found[-1] == (f"{name}.csv", severity, None, column, summary)
    first = 3 if "order" in summary else 2  # the first row has no row before it
    assert [p[2] for p in found[:5]] == list(range(first, first + 5))
    assert {p[1] for p in found} == {severity}


# --- objects.csv -------------------------------------------------------------------------


def test_boxes_and_scores_are_read_exactly(tmp_path):
    rows = ("1000,1,wide,100,0,200,50,0.25\n"    # y max below x min: still a box
            "1000,2,tall,0,100,50,200,\n"        # x max below y min; no score: NaN
            "1500,3,,0,0,200,50,1\n"             # y max below x max
            "1500,4,point,7.5,7.5,7.5,7.5,0\n"
            "2000,1,wide,,,,,\n")                # gone
    folder = folder_with(tmp_path, objects=SCORED + rows)
    assert problems(folder) == []
    objects = read_recording(folder).objects
    assert objects.t_ns.tolist() == [1000, 1000, 1500, 1500, 2000]
    assert objects.object_id.tolist() == [1, 2, 3, 4, 1]
    assert objects.label.tolist() == ["wide", "tall", "", "point", "wide"]
    assert objects.box[:4].tolist() == [[100, 0, 200, 50], [0, 100, 50, 200], [0, 0, 200, 50],
                                        [7.5, 7.5, 7.5, 7.5]]
    assert np.isnan(objects.box[4]).all()
    assert np.array_equal(objects.score, [0.25, np.nan, 1.0, 0.0, np.nan], equal_nan=True)
    unscored = folder_with(sub(tmp_path, "unscored"), objects=OBJECTS + "1000,1,cup,1,1,2,2\n")
    assert np.isnan(read_recording(unscored).objects.score).tolist() == [True]


def test_a_header_only_objects_file_is_no_objects(tmp_path):
    objects = read_recording(folder_with(tmp_path, objects=OBJECTS)).objects
    assert len(objects) == 0 and objects.box.shape == (0, 4) and objects.score.shape == (0,)


def test_objects_out_of_time_order_are_read_sorted_with_a_warning_at_the_first(tmp_path):
    rows = "".join(f"{t},{i},o{i},1,1,2,2\n" for i, t in enumerate((1000, 1300, 1200, 1500, 1400)))
    folder = folder_with(tmp_path, objects=OBJECTS + rows)
    assert problems(folder) == [("objects.csv", "warning", 4, "timestamp [ns]",
                                 "rows are not in time order; they are read sorted by timestamp")]
    with pytest.warns(RecordingWarning, match="line 4"):
        objects = read_recording(folder).objects
    assert objects.t_ns.tolist() == [1000, 1200, 1300, 1400, 1500]
    assert objects.object_id.tolist() == [0, 2, 1, 4, 3]
    assert objects.label.tolist() == ["o0", "o2", "o1", "o4", "o3"]
    two = folder_with(sub(tmp_path, "two"), objects=OBJECTS + "1500,1,a,1,1,2,2\n1000,2,b,1,1,2,2\n")
    assert [p[2] for p in problems(two)] == [3]


# --- intents.csv -------------------------------------------------------------------------


def test_intents_name_unknown_objects_and_read_without_objects_or_intention(tmp_path):
    folder = folder_with(tmp_path, objects=OBJECTS + "1000,1,cup,1,1,2,2\n",
                         intents=INTENTS + "1,1000,1500\n9,1200,1800\n")
    assert problems(folder) == [("intents.csv", "warning", 3, "object id",
                                 "object 9 is not in objects.csv")]
    with pytest.warns(RecordingWarning, match="line 3"):
        rec = read_recording(folder)
    assert [(s.object_id, s.start_ns, s.end_ns, s.intention) for s in rec.intents] == [
        (1, 1000, 1500, ""), (9, 1200, 1800, "")]
    alone = folder_with(sub(tmp_path, "alone"), intents=INTENTS + "4,1000,1500\n")
    assert problems(alone) == []
    assert [s.object_id for s in read_recording(alone).intents] == [4]


# --- events.csv --------------------------------------------------------------------------


def test_events_out_of_order_name_the_row_that_goes_back_not_a_repeated_one(tmp_path):
    from mindeye_kit.recording.reader import read_events

    folder = folder_with(tmp_path, events="timestamp [ns],name\n1000,a\n1500,b\n1500,c\n1200,d\n")
    assert problems(folder) == [("events.csv", "error", 5, "timestamp [ns]",
                                 "timestamp 1200 is before the one above it (1500); rows must be "
                                 "in start order: sort the file by timestamp")]
    log = ProblemLog(strict=False)
    events = read_events(folder / "events.csv", log, sort=True)
    assert [ev.name for ev in events] == ["a", "d", "b", "c"]
    assert [(p.file, p.severity, p.line) for p in log.problems] == [
        (str(folder / "events.csv"), "warning", 5)]


def test_a_gone_object_does_not_hide_another_rows_inverted_box(tmp_path):
    folder = folder_with(tmp_path, objects=OBJECTS + "1000,1,cup,,,,\n1000,2,kettle,50,10,40,20\n")
    assert only_problem(folder) == ("objects.csv", "error", 3, None,
                                    "x max/y max is less than x min/y min; swap them")


def test_objects_sorted_keep_the_file_order_within_a_timestamp_and_warn_at_the_drop(tmp_path):
    """A frame's rows (one timestamp) stay in the order the detector wrote them; the warning
    names the row where time goes back, not an earlier repeated timestamp."""
    rows = "".join(f"{t},{oid},o{oid},1,1,2,2\n" for t in range(1199, 999, -1) for oid in (1, 2))
    folder = folder_with(tmp_path, objects=OBJECTS + rows)
    assert [p[2] for p in problems(folder)] == [4]  # line 3 repeats line 2's time
    objects = quietly(folder).objects
    assert objects.t_ns.tolist() == [t for t in range(1000, 1200) for _ in (1, 2)]
    assert objects.object_id.tolist() == [1, 2] * 200


def test_a_file_given_for_a_recording_is_named_with_what_a_recording_is(tmp_path):
    from mindeye_kit.errors import RecordingError

    (tmp_path / "gaze.csv").write_text(GAZE)
    with pytest.raises(RecordingError) as refused:
        read_recording(tmp_path / "gaze.csv")
    assert str(refused.value) == (f"{tmp_path / 'gaze.csv'}: is a file; a recording is a folder "
                                  "holding info.json and gaze.csv")


# --- blinks.csv and fixations.csv ---------------------------------------------------------


def test_importers_sort_intervals_stably_keeping_each_rows_own_columns(tmp_path):
    from mindeye_kit.recording.reader import read_intervals_with_columns

    rows = "".join(f"{k},{t},{t + 5}\n" for k, t in enumerate(t for t in range(1199, 999, -1)
                                                               for _ in (1, 2)))
    (tmp_path / "blinks.csv").write_text(f"blink id,{INTERVALS}\n" + rows)
    table, columns = read_intervals_with_columns(tmp_path / "blinks.csv", ProblemLog(strict=True),
                                                 sort=True)
    assert table[:, 0].tolist() == [t for t in range(1000, 1200) for _ in (1, 2)]
    ids = [int(i) for i in columns["blink id"]]
    assert ids == [k for t in range(199, -1, -1) for k in (2 * t, 2 * t + 1)]
