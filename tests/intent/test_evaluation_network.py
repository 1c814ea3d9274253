"""`evaluate` with a network trained per fold (the one part of tests/intent/test_evaluation.py's
protocol that needs torch): its training is reported per fold and its progress bar follows the
caller's choice. Slow, so apart from the fast file `make mutation` runs against."""

from __future__ import annotations

import pytest

from mindeye_kit.gaze.windows import WindowSpec, recording_tracks
from mindeye_kit.intent.evaluation import evaluate
from mindeye_kit.intent.training import TrainConfig

from .conftest import make_recording

SPEC = WindowSpec()


@pytest.mark.slow
def test_a_network_fold_reports_its_epochs_and_shows_its_bar_only_when_asked(capsys):
    tracks = [recording_tracks(make_recording(i, seconds=8, subject=f"s{i}"), SPEC)
              for i in range(2)]
    cfg = TrainConfig(epochs=1, max_train_windows=60, seed=0)
    result, _ = evaluate(tracks, "loso", ["midas-net"], spec=SPEC, cfg=cfg, progress=False)
    rows = result["models"]["midas-net"]["folds"]
    assert [(r["test"], r["epochs_run"]) for r in rows] == [("s0", 1), ("s1", 1)]
    assert all(0 < r["train_windows"] <= 60 for r in rows)
    assert capsys.readouterr().err == ""  # no bar of the training either
    evaluate(tracks, "loso", ["midas-net"], spec=SPEC, cfg=cfg, progress=True)
    err = capsys.readouterr().err
    assert "s0 midas-net" in err and "s1 midas-net" in err  # each fit's bar names its unit
