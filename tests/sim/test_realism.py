"""The simulator-against-real-gaze measures (sim/realism.py) on recordings written here with
known answers, and on the real files of ../shared/data when they are there."""

import numpy as np
import pytest

from mindeye_kit.recording import write_recording
from mindeye_kit.sim.realism import arrival_leads, interval_amplitudes, ks, lund_kinematics
from mindeye_kit.types import GazeTable, IntentSegment, ObjectTable, Recording

T0 = 1_000_000_000_000


def test_amplitudes_between_consecutive_fixations_skip_long_gaps():
    t = np.arange(0, 30) * 100_000_000 + T0  # 10 Hz
    x = np.r_[np.zeros(10), np.full(10, 30.0), np.full(10, 30.0)]
    y = np.r_[np.zeros(10), np.zeros(10), np.full(10, 40.0)]
    starts = [t[0], t[10], t[20]]
    ends = [t[9], t[19], t[29]]
    assert interval_amplitudes(starts, ends, x, y, t) == pytest.approx([30.0, 40.0])
    late = [t[0], t[10], t[25]]  # 0.6 s after the second ends: a gap, no saccade counted
    assert interval_amplitudes(late, [t[9], t[19], t[29]], x, y, t) == pytest.approx([30.0])


def test_arrival_is_the_start_of_the_last_run_of_gaze_nearest_the_target(tmp_path):
    """Gaze on B, then on A for the last 0.4 s before the segment's end, with one lost sample
    in the run (lost samples do not break it); a second segment on B is never reached."""
    rate = 50
    t = T0 + np.arange(3 * rate) * (1_000_000_000 // rate)
    x = np.where(np.arange(t.size) < t.size - 20, 700.0, 300.0)
    x[-5] = np.nan
    gaze = GazeTable(t, x, np.full(t.size, 500.0), np.ones(t.size, bool))
    boxes = [[260, 460, 340, 540], [660, 460, 740, 540]]
    objects = ObjectTable(np.array([T0, T0], np.int64), np.array([1, 2], np.int64),
                          np.array(["cup", "kettle"], object), np.asarray(boxes, float),
                          np.ones(2))
    end = int(t[-1])
    info = {"format": "mindeye-recording", "version": 1, "recording_id": "r", "subject": "s",
            "scene_width": 1000, "scene_height": 1000}
    rec = Recording(info=info, gaze=gaze, objects=objects,
                    intents=[IntentSegment(1, end - 1_500_000_000, end, "use the cup"),
                             IntentSegment(2, end - 1_000_000_000, end, "use the kettle")])
    write_recording(rec, tmp_path / "r")
    leads, unreached = arrival_leads(tmp_path)
    assert leads == pytest.approx([19 / rate])
    assert unreached == 1


def test_ks_distance_of_identical_and_disjoint_samples():
    assert ks([1, 2, 3], [1, 2, 3])["ks"] == 0.0
    assert ks([1, 2, 3], [10, 11, 12])["ks"] == 1.0
    assert ks([], [1])["ks"] is None


def test_real_lund_coded_fixations_and_saccades(shared_data):
    got = lund_kinematics(shared_data / "lund2013-dev")
    assert len(got["fixation_s"]) > 20 and len(got["saccade_deg"]) > 20
    assert min(got["fixation_s"]) > 0 and min(got["saccade_deg"]) >= 0


def test_lost_gaze_counts_losses_longer_than_a_blink_per_recording(tmp_path):
    """A 3 s recording at 30 Hz that loses its gaze for the last 1.5 s: the first 0.5 s of
    the loss is held (a blink), the remaining second is lost, a third of the grid."""
    from mindeye_kit.sim.realism import lost_gaze_shares

    rate = 30
    n = 3 * rate
    t = T0 + np.round(np.arange(n) * 1e9 / rate).astype(np.int64)
    valid = np.arange(n) < n // 2
    gaze = GazeTable(t, np.where(valid, 500.0, np.nan), np.full(n, 500.0), valid)
    objects = ObjectTable(np.array([T0], np.int64), np.array([1], np.int64),
                          np.array(["cup"], object), np.array([[460.0, 460, 540, 540]]),
                          np.ones(1))
    info = {"format": "mindeye-recording", "version": 1, "recording_id": "r", "subject": "s",
            "scene_width": 1000, "scene_height": 1000}
    write_recording(Recording(info=info, gaze=gaze, objects=objects, intents=[]), tmp_path / "r")
    [share] = lost_gaze_shares(tmp_path)
    assert share == pytest.approx(1 / 3, abs=0.02)
