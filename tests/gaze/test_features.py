"""object_features against hand-computed values (DESIGN.md: [gx, gy, ratio], ratio = d1 / d2)."""

import math

import numpy as np
import pytest

from mindeye_kit.gaze.features import RATIO_MAX, object_features


def test_hand_computed_values():
    # box centre (150, 200); d1 = |(200, 300) - (150, 200)| = sqrt(50^2 + 100^2)
    box = (100.0, 100.0, 200.0, 300.0)
    f = object_features([150.0, 450.0], [250.0, 200.0], box, (1000, 500))
    d1 = math.sqrt(50 ** 2 + 100 ** 2)
    assert f.shape == (2, 3)
    np.testing.assert_allclose(f[0], [0.15, 0.5, d1 / 50.0])
    np.testing.assert_allclose(f[1], [0.45, 0.4, d1 / 300.0])


def test_ratio_is_capped_at_the_centre_and_nan_gaze_stays_nan():
    box = np.array([[0.0, 0.0, 10.0, 10.0], [0.0, 0.0, 10.0, 10.0]])
    f = object_features([5.0, np.nan], [5.0, 3.0], box, (100, 100))
    assert f[0, 2] == pytest.approx(RATIO_MAX)
    assert np.isnan(f[1]).all() or np.isnan(f[1, [0, 2]]).all()


def test_ratio_does_not_depend_on_scene_size_but_coordinates_do():
    box = (10.0, 20.0, 30.0, 60.0)
    a = object_features([40.0], [40.0], box, (100, 100))
    b = object_features([40.0], [40.0], box, (400, 200))
    assert a[0, 2] == pytest.approx(b[0, 2])
    np.testing.assert_allclose(b[0, :2], [0.1, 0.2])


def test_bad_scene_size_is_refused():
    with pytest.raises(ValueError, match="scene size"):
        object_features([1.0], [1.0], (0, 0, 1, 1), (0, 10))


def test_offset_feature_set_adds_the_gaze_offset_from_the_box_centre():
    box = (100.0, 100.0, 200.0, 300.0)  # centre (150, 200)
    paper = object_features([150.0, 450.0], [250.0, 200.0], box, (1000, 500))
    f = object_features([150.0, 450.0], [250.0, 200.0], box, (1000, 500), "paper+offset")
    assert f.shape == (2, 6)
    np.testing.assert_allclose(f[:, :3], paper)
    np.testing.assert_allclose(f[:, 3:5], [[0.0, 0.1], [0.3, 0.0]])
    np.testing.assert_allclose(f[:, 5], np.log(np.array([50.0, 300.0]) / math.hypot(1000, 500)))


def test_offset_tells_a_far_gaze_on_a_big_box_from_a_near_gaze_on_a_small_one():
    # The same ratio (2.0) for both: only the offset columns tell the distances apart.
    big, small = (0.0, 0.0, 200.0, 200.0), (0.0, 0.0, 20.0, 20.0)
    d1_big, d1_small = math.hypot(100, 100), math.hypot(10, 10)
    a = object_features([100.0 + d1_big / 2], [100.0], big, (1000, 1000), "paper+offset")
    b = object_features([10.0 + d1_small / 2], [10.0], small, (1000, 1000), "paper+offset")
    assert a[0, 2] == pytest.approx(b[0, 2]) == pytest.approx(2.0)
    assert a[0, 3] == pytest.approx(10 * b[0, 3])
    assert a[0, 5] == pytest.approx(b[0, 5] + math.log(10))


def test_an_unknown_feature_set_is_named():
    from mindeye_kit.gaze.windows import WindowSpec

    with pytest.raises(ValueError, match=r"'paper\+size'.*paper, paper\+offset"):
        WindowSpec(features="paper+size")
