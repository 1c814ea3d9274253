"""Resampling to the model's grid, blink hold, labels, object presence and candidate selection
(mindeye_kit.gaze.windows), against hand-computed values."""

import numpy as np
import pytest

from mindeye_kit.gaze.windows import (WindowSpec, recording_tracks, resample_to_grid, run_lengths,
                                      segment_queries, sliding_windows)
from mindeye_kit.types import GazeTable, IntentSegment, ObjectTable, Recording

MS = 1_000_000


def test_resample_interpolates_onto_the_grid():
    t = np.array([0, 50, 100]) * MS
    x = np.array([0.0, 10.0, 20.0])
    tg, hx, hy, has = resample_to_grid(t, x, x * 2, np.ones(3, bool), WindowSpec(rate_hz=30.0))
    np.testing.assert_array_equal(tg, [0, 33333333, 66666667, 100000000])
    np.testing.assert_allclose(hx, [0.0, 6.6666666, 13.3333334, 20.0], atol=1e-6)
    np.testing.assert_allclose(hy, 2 * hx)
    assert has.all()


def test_blinks_hold_the_last_gaze_then_give_no_gaze():
    rate = 10.0  # grid step 100 ms
    t = np.arange(0, 20) * 100 * MS
    x = np.arange(20, dtype=float)
    x[3:5] = np.nan  # a 200 ms blink: held
    x[8:16] = np.nan  # 800 ms: held for 500 ms, then no gaze
    tg, hx, _, has = resample_to_grid(t, x, x, np.ones(20, bool),
                                      WindowSpec(rate_hz=rate, max_hold_s=0.5))
    assert list(hx[2:6]) == [2.0, 2.0, 2.0, 5.0]
    assert has[8:13].all() and (hx[8:13] == 7.0).all()
    assert not has[13:16].any()
    assert has[16]


def test_a_long_gap_between_samples_is_not_interpolated():
    t = np.array([0, 1000]) * MS
    tg, hx, _, has = resample_to_grid(t, np.array([0.0, 10.0]), np.array([0.0, 10.0]),
                                      np.ones(2, bool), WindowSpec(rate_hz=10.0, max_gap_s=0.25,
                                                                   max_hold_s=0.3))
    assert has[0] and has[-1]
    assert not has[4:10].any()


def test_an_isolated_valid_sample_reaches_the_grid():
    # 25 Hz raw gaze with every sample but two lost, as GAIPAT's table gaze often is: neither
    # valid sample has a valid neighbour to interpolate with, yet both must reach the grid.
    t = np.arange(0, 25) * 40 * MS
    x = np.full(25, np.nan)
    x[5], x[17] = 50.0, 170.0  # at 200 ms and 680 ms
    tg, hx, _, has = resample_to_grid(t, x, x, np.ones(25, bool),
                                      WindowSpec(rate_hz=10.0, max_hold_s=0.15))
    assert list(tg[:8] // MS) == [0, 100, 200, 300, 400, 500, 600, 700]
    assert has[2] and hx[2] == 50.0  # exactly on the grid: the sample itself
    assert has[3] and hx[3] == 50.0  # held (100 ms <= max_hold_s)
    assert not has[4] and not has[5]
    assert has[7] and hx[7] == 170.0  # 680 ms: the latest valid sample in (600, 700] ms
    assert not has[6]


def test_run_lengths():
    np.testing.assert_array_equal(run_lengths(np.array([1, 1, 0, 1, 1, 1], bool)),
                                  [1, 2, 0, 1, 2, 3])


def _recording(n_objects=24, seconds=4.0, gaze_on=3):
    rate = 100.0
    n = int(seconds * rate)
    t = (np.arange(n) * 10 * MS).astype(np.int64)
    boxes = np.array([[40.0 * k, 0.0, 40.0 * k + 30.0, 30.0] for k in range(n_objects)])
    cx = (boxes[gaze_on, 0] + boxes[gaze_on, 2]) / 2
    gaze = GazeTable(t, np.full(n, cx), np.full(n, 15.0), np.ones(n, bool))
    objects = ObjectTable(np.zeros(n_objects, np.int64), np.arange(1, n_objects + 1),
                          np.array(["b"] * n_objects, object), boxes, np.ones(n_objects))
    intents = [IntentSegment(gaze_on + 1, 2000 * MS, 3000 * MS, "grasp it")]
    info = {"recording_id": "r", "subject": "s", "scene_width": 1000, "scene_height": 100}
    return Recording(info=info, gaze=gaze, objects=objects, intents=intents)


def test_candidates_keep_24_objects_from_giving_24x_windows():
    spec = WindowSpec(rate_hz=30.0, window=15, max_candidates=4)
    tracks = recording_tracks(_recording(), spec)
    ws = sliding_windows(tracks, spec, stride=1)
    ends = np.unique(ws.t_ns)
    assert len(ws) == 4 * ends.size  # 4 candidates per window end, not 24
    # The looked-at object (id 4) and its neighbours are the candidates, best first.
    # Ties (ids 3 and 5, then 2 and 6, equally far) go to the lower id.
    assert list(ws.object_id[:4]) == [4, 3, 5, 2]


def test_labels_come_from_intents_at_the_window_end():
    spec = WindowSpec(rate_hz=30.0, window=15, max_candidates=2)
    ws = sliding_windows(recording_tracks(_recording(), spec), spec, stride=1)
    on_target = ws.object_id == 4
    inside = (ws.t_ns >= 2000 * MS) & (ws.t_ns <= 3000 * MS)
    np.testing.assert_array_equal(ws.labels.astype(bool), on_target & inside)
    # each intent window knows where its segment ends (for --rank-span); others hold 0
    np.testing.assert_array_equal(ws.segment_end_ns, np.where(on_target & inside, 3000 * MS, 0))
    assert ws.windows.shape[1:] == (15, 3)
    # ratio is the cap while the gaze is on the centre of object 4
    assert ws.windows[on_target][:, :, 2].min() == pytest.approx(10.0)


def test_an_object_needs_its_box_for_the_whole_window():
    rec = _recording(n_objects=2, gaze_on=1)
    # object 2 is gone at 1 s and back at 2 s
    ob = rec.objects
    rec.objects = ObjectTable(np.array([0, 0, 1000, 2000]) * MS, np.array([1, 2, 2, 2]),
                              np.array(["b"] * 4, object),
                              np.vstack([ob.box[0], ob.box[1], [np.nan] * 4, ob.box[1]]),
                              np.ones(4))
    spec = WindowSpec(rate_hz=30.0, window=15)
    ws = sliding_windows(recording_tracks(rec, spec), spec, stride=1)
    t2 = ws.t_ns[ws.object_id == 2]
    assert not ((t2 >= 1000 * MS) & (t2 < 2000 * MS + 14 * 33 * MS)).any()
    assert (t2 > 2500 * MS).any() and (t2 < 1000 * MS).any()


def test_segment_queries_hold_the_candidates_at_each_segment_end():
    spec = WindowSpec(rate_hz=30.0, window=15, max_candidates=3)
    queries = segment_queries(recording_tracks(_recording(), spec), spec)
    assert len(queries) == 1
    q = queries[0]
    assert q.target_id == 4 and q.object_ids[0] == 4 and q.windows.shape == (3, 15, 3)
