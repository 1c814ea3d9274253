"""The registered intent classifiers as the session creates them: mindeye-net from the shipped
checkpoint with no configuration, options validated by name."""

import numpy as np
import pytest

from mindeye_kit.errors import ConfigError
from mindeye_kit.gaze.windows import WindowSpec, features_at
from mindeye_kit.intent.checkpoint import shipped_checkpoint
from mindeye_kit.intent.online import spec_of
from mindeye_kit.plugins import PluginHost


@pytest.fixture(scope="module")
def host():
    return PluginHost(load_entry_points=False)


def _window(gaze_xy, box=(500.0, 500.0, 580.0, 580.0), n=30, features="paper"):
    rng = np.random.default_rng(0)  # fixational jitter and tracker noise, 8 px
    gx = gaze_xy[0] + rng.normal(0, 8, n)
    gy = gaze_xy[1] + rng.normal(0, 8, n)
    return features_at(gx, gy, np.ones(n, bool), np.array(box), (1088, 1080), features)[None]


def test_shipped_checkpoint_is_small_and_loads_with_no_configuration(host):
    path = shipped_checkpoint("mindeye-net")
    assert path.is_file() and path.stat().st_size < 2_000_000
    clf = host.create("intent_classifier", "mindeye-net")
    assert clf.feature_rate_hz == 30.0 and clf.window == 30
    # A second of gaze on the object reads as intent; gaze far away does not.
    features = spec_of(clf).features  # the checkpoint's own feature set
    on = clf.score(_window((540.0, 540.0), features=features))[0]
    away = clf.score(_window((150.0, 900.0), features=features))[0]
    assert on > 0.5 > away


def test_the_shipped_checkpoint_records_its_data_recipe_and_operating_point():
    """Issue #14: the default says what it was trained on (real and synthetic gaze, in what
    share) and where its operating point was chosen, so a lab can judge and remake it."""
    from mindeye_kit.intent.checkpoint import load_checkpoint

    trained_on = load_checkpoint(shipped_checkpoint("mindeye-net")).trained_on
    assert len(trained_on["datasets"]) == 2 and len(trained_on["real_subjects"]) == 6
    assert trained_on["recipe"]["extra_share"] == trained_on["config"]["extra_share"] == 0.25
    assert 0 < trained_on["train_windows_extra"] < trained_on["train_windows"]
    point = trained_on["operating_point"]
    assert point["threshold"] == 0.5 and point["hold_s"] == 0.25
    assert point["shift"] in point["shifts"] and point["nearest_false_per_min"] > 0


def test_dwell_is_configurable_and_typos_are_named(host):
    clf = host.create("intent_classifier", "dwell", {"threshold_s": 0.2})
    assert clf.threshold_s == 0.2
    with pytest.raises(ConfigError, match="threshold_ms"):
        host.create("intent_classifier", "dwell", {"threshold_ms": 200})
    with pytest.raises(ConfigError, match="chekpoint"):
        host.create("intent_classifier", "mindeye-net", {"chekpoint": "x.pt"})


def test_doctor_reports_a_missing_checkpoint(host, tmp_path):
    factory = host.get("intent_classifier", "midas-net").factory
    problems = factory.doctor(checkpoint=str(tmp_path / "none.pt"))
    assert problems and "mindeye train" in problems[0]
    assert WindowSpec().window == 30
