"""The gaze-only references for target_top1: they find the dwelt-on object, per subject."""

import json
import subprocess
import sys

from mindeye_kit.intent.reference_eval import reference_report


def test_references_find_the_object_dwelt_on(recording_factory):
    recordings = [recording_factory(s, seconds=30, subject=f"s{s % 3}") for s in range(6)]
    report = reference_report(recordings)
    assert report["segments"] == sum(len(r.intents) for r in recordings) > 10
    # The labelled dwell ends at the segment end: the last second points at the target.
    assert report["nearest_median_gaze"]["last_1s"] > 0.9
    ranker = report["learned_ranker_loso"]
    assert set(ranker["per_subject"]) == {"s0", "s1", "s2"}
    assert ranker["mean"] > 0.9
    assert report["boosted_ranker_loso"]["mean"] > 0.9
    # At the end the gaze is on the target; 1.5 s earlier most 1.6-2.6 s dwells had not begun.
    arrival = report["before_the_end"]
    assert arrival["0s"]["in_candidates"] > 0.95 and arrival["0s"]["nearest_candidate"] > 0.9
    assert arrival["1.5s"]["nearest_candidate"] < arrival["0s"]["nearest_candidate"] - 0.2


def test_reference_eval_command_refuses_a_dataset_without_intents(tmp_path):
    result = subprocess.run([sys.executable, "-m", "mindeye_kit.intent.reference_eval",
                             str(tmp_path / "nothing")], capture_output=True, text=True,
                            timeout=120)
    assert result.returncode != 0
    assert "does not exist" in result.stderr and "Traceback" not in result.stderr
