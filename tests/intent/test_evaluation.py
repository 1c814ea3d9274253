"""The evaluation protocols' decisions with known answers: the splits, the references (the
top-1 ceiling, the majority rate, the nearest-median-gaze top-1), and what `evaluate` puts in
each fold's row and in the result. The models here are small classifiers defined in the test
(scored as they are, or fitted per fold): no network is trained, so it all runs in seconds."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from mindeye_kit.gaze.windows import (WindowSpec, recording_tracks, segment_queries,
                                      sliding_windows)
from mindeye_kit.intent.data import DatasetError
from mindeye_kit.intent.evaluation import (FoldBench, FoldFit, evaluate, fit_and_score,
                                           kfold_splits, loso_splits, majority_rate,
                                           nearest_median_gaze_top1, target_top1_ceiling,
                                           visible_boxes)
from mindeye_kit.intent.metrics import auc, binary_metrics, roc_curve, target_top1
from mindeye_kit.intent.training import TrainConfig
from mindeye_kit.types import GazeTable, IntentSegment, ObjectTable, Recording

from .conftest import make_recording

SPEC = WindowSpec()
S = 1_000_000_000


class Ratio:
    """Scores a window by its last sample's ratio (1 inside the object's circle): a fixed,
    non-trivial model whose numbers can be recomputed here."""

    feature_rate_hz = 30.0
    window = 30

    def score(self, windows):
        return np.clip(np.asarray(windows)[:, -1, 2] / 2.0, 0.0, 1.0).astype(np.float64)


class Learner(Ratio):
    """A Trainable classifier: remembers what each fold's fit() got and answers its share of
    positives for every window."""

    def __init__(self):
        self.fits = []

    def fit(self, windows, labels):
        self.fits.append((windows.shape, int(np.sum(labels))))
        self.rate = float(np.mean(labels))

    def score(self, windows):
        return np.full(len(windows), self.rate)


def tracks_of(recs):
    return [recording_tracks(r, SPEC) for r in recs]


@pytest.fixture(scope="module")
def recs():
    return [make_recording(i, seconds=20, subject=f"s{i // 2}") for i in range(4)]


@pytest.fixture(scope="module")
def tracks(recs):
    return tracks_of(recs)


# --- splits ---------------------------------------------------------------------------------

def test_kfold_refuses_too_few_folds_or_recordings(tracks):
    with pytest.raises(DatasetError, match=r"^--folds must be at least 2, got 1$"):
        kfold_splits(tracks, 1, 0)
    with pytest.raises(DatasetError) as e:
        kfold_splits(tracks, 5, 0)
    assert str(e.value) == ("5-fold needs at least 5 recordings; the dataset has 4. "
                            "Use fewer --folds or a larger dataset")
    assert len(kfold_splits(tracks, 4, 0)) == 4  # k == n is enough
    assert len(kfold_splits(tracks, 2, 0)) == 2


def test_kfold_parts_cover_every_recording_once_and_follow_the_seed():
    seven = [None] * 7
    splits = kfold_splits(seven, 3, seed=1)
    assert [name for name, _, _ in splits] == ["fold 1", "fold 2", "fold 3"]
    tests = [list(te) for _, _, te in splits]
    assert sorted(len(t) for t in tests) == [2, 2, 3] and len(tests[0]) == 3  # array_split
    assert sorted(i for t in tests for i in t) == list(range(7))
    for _, train_idx, test_idx in splits:
        assert list(test_idx) == sorted(test_idx)
        assert list(train_idx) == sorted(set(range(7)) - set(test_idx))
    again = kfold_splits(seven, 3, seed=1)
    assert all((a[2] == b[2]).all() for a, b in zip(splits, again))
    other = kfold_splits(seven, 3, seed=2)
    assert any(list(a[2]) != list(b[2]) for a, b in zip(splits, other))


def test_loso_holds_out_each_subject_in_order(tracks):
    splits = loso_splits([tracks[2], tracks[0], tracks[3], tracks[1]])  # s1 s0 s1 s0
    assert [(name, list(tr), list(te)) for name, tr, te in splits] == [
        ("s0", [0, 2], [1, 3]), ("s1", [1, 3], [0, 2])]
    with pytest.raises(DatasetError) as e:
        loso_splits(tracks[:2])  # both s0
    assert str(e.value) == ("loso needs recordings of at least 2 subjects; the dataset has 1 "
                            "(s0). Use --protocol kfold, or add subjects")
    with pytest.raises(DatasetError, match=r"the dataset has 0 \(none\)\. Use"):
        loso_splits([])


# --- references ----------------------------------------------------------------------------

def test_top1_ceiling_counts_shared_ends_per_recording(tracks):
    assert np.isnan(target_top1_ceiling([]))
    a = replace(tracks[0], recording_id="a", segments=[(1, 0, 5), (2, 0, 5), (3, 0, 9)])
    b = replace(tracks[0], recording_id="b", segments=[(1, 0, 5)])
    assert target_top1_ceiling([a]) == pytest.approx(2 / 3)
    assert target_top1_ceiling([a, b]) == pytest.approx(3 / 4)  # b's end is its own


def test_majority_rate_is_the_larger_class_over_all_windows():
    assert np.isnan(majority_rate([]))
    assert np.isnan(majority_rate([np.zeros(0)]))
    assert majority_rate([[True, False, False]]) == pytest.approx(2 / 3)
    assert majority_rate([[1, 1, 0]]) == pytest.approx(2 / 3)
    assert majority_rate([[1], [0, 0, 0]]) == pytest.approx(3 / 4)  # pooled, not averaged
    assert majority_rate([[1, 1]]) == 1.0
    assert majority_rate([[True]]) == 1.0  # one window is a class too


def objects(rows):
    """ObjectTable from (t_s, id, box) rows in the given order (not sorted)."""
    t = np.array([int(r[0] * S) for r in rows], np.int64)
    return ObjectTable(t, np.array([r[1] for r in rows], np.int64),
                       np.array([f"o{r[1]}" for r in rows], object),
                       np.array([r[2] for r in rows], float), np.ones(len(rows)))


GONE = [np.nan] * 4


def test_visible_boxes_takes_each_objects_last_row_at_or_before_the_time():
    table = objects([(2.0, 3, [0, 0, 10, 10]),   # object 3 moves at 2 s, listed first
                     (0.0, 3, [50, 50, 60, 60]),
                     (0.0, 1, [1, 1, 2, 2]),
                     (1.0, 1, GONE),               # object 1 is gone from 1 s
                     (1.5, 2, [5, 5, 6, 6])])      # object 2 appears at 1.5 s
    ids, boxes = visible_boxes(table, int(1.5 * S))  # exactly at object 2's first row
    assert ids.tolist() == [2, 3] and ids.dtype == np.int64
    assert boxes.tolist() == [[5, 5, 6, 6], [50, 50, 60, 60]]
    ids, boxes = visible_boxes(table, 2 * S)
    assert ids.tolist() == [2, 3] and boxes[1].tolist() == [0, 0, 10, 10]
    ids, boxes = visible_boxes(table, int(0.5 * S))
    assert ids.tolist() == [1, 3] and boxes[0].tolist() == [1, 1, 2, 2]
    ids, boxes = visible_boxes(table, -1)
    assert ids.size == 0 and boxes.shape == (0, 4) and ids.dtype == np.int64


def gaze_recording(t_s, x, y, boxes, intents, valid=None):
    t = np.array([int(round(v * S)) for v in t_s], np.int64)
    ok = np.ones(t.size, bool) if valid is None else np.asarray(valid, bool)
    return Recording({"recording_id": "g", "subject": "s", "scene_width": 100,
                      "scene_height": 100},
                     GazeTable(t, np.asarray(x, float), np.asarray(y, float), ok),
                     objects=objects([(0.0, oid, box) for oid, box in boxes]),
                     intents=intents)


BOXES = [(1, [0, 0, 10, 10]), (2, [40, 0, 50, 10])]  # centres (5, 5) and (45, 5)


def test_nearest_median_gaze_uses_the_valid_gaze_of_the_last_second():
    assert nearest_median_gaze_top1([]) == (pytest.approx(np.nan, nan_ok=True), 0)
    # samples at 1.0 s (the window's first instant) and 2.0 s (its end) count; 0.9 and 2.1 not
    t = [0.9, 1.0, 1.5, 2.0, 2.1]
    x = [45, 44, 46, 45, 45]
    seg2 = IntentSegment(2, int(1.5 * S), 2 * S)
    seg1 = IntentSegment(1, int(1.5 * S), 2 * S)
    rec = gaze_recording(t, x, [5] * 5, BOXES, [seg2, seg1])
    assert nearest_median_gaze_top1([rec]) == (0.5, 2)  # object 2 right, object 1 wrong
    # three of five near object 1: inside the window only two are, and the median is near 2
    rec = gaze_recording(t, [5, 45, 5, 45, 5], [5] * 5, BOXES, [seg2])
    assert nearest_median_gaze_top1([rec]) == (1.0, 1)
    rec = gaze_recording(t, [45, 5, 5, 5, 45], [5] * 5, BOXES, [seg1])
    assert nearest_median_gaze_top1([rec]) == (1.0, 1)
    # invalid samples are left out of the median
    rec = gaze_recording(t, [45, 5, 5, 45, 45], [5] * 5, BOXES, [seg2],
                         valid=[1, 0, 0, 1, 1])
    assert nearest_median_gaze_top1([rec]) == (1.0, 1)
    # a window of only invalid gaze counts as a miss, not as no segment
    rec = gaze_recording(t, x, [5] * 5, BOXES, [seg2], valid=[1, 0, 0, 0, 1])
    assert nearest_median_gaze_top1([rec]) == (0.0, 1)
    # a longer last_s reaches the 0.9 s sample
    rec = gaze_recording(t, [5, 5, 45, 45, 45], [5] * 5, BOXES, [seg1])
    assert nearest_median_gaze_top1([rec], last_s=1.0)[0] == 0.0
    rec = gaze_recording(t, [5, 5, 5, 45, 45], [5] * 5, BOXES, [seg1])
    assert nearest_median_gaze_top1([rec], last_s=1.2)[0] == 1.0


def test_nearest_median_gaze_ties_go_to_the_lower_id_and_needs_a_visible_object():
    seg = IntentSegment(1, 0, 2 * S)
    rec = gaze_recording([1.5, 2.0], [25, 25], [5, 5], BOXES, [seg])  # halfway
    assert nearest_median_gaze_top1([rec]) == (1.0, 1)
    seg = IntentSegment(2, 0, 2 * S)
    rec = gaze_recording([1.5, 2.0], [25, 25], [5, 5], BOXES, [seg])
    assert nearest_median_gaze_top1([rec]) == (0.0, 1)
    rec = gaze_recording([1.5, 2.0], [45, 45], [5, 5], [], [seg])  # nothing on the scene
    assert nearest_median_gaze_top1([rec]) == (0.0, 1)


# --- one fold --------------------------------------------------------------------------------

def bench(tracks, classifiers, stride=3):
    return FoldBench(tracks, SPEC, TrainConfig(seed=0), stride, classifiers, False)


def test_a_fold_row_scores_the_test_part_with_the_classifier_as_it_is(tracks):
    unit = FoldFit(1, "fold 2", (0, 1), (2, 3), "ratio")
    row, labels, probs = fit_and_score(bench(tracks, {"ratio": Ratio()}, stride=2), unit)
    sets = [sliding_windows(tracks[i], SPEC, 2) for i in (2, 3)]
    want_labels = np.concatenate([s.labels for s in sets])
    want_probs = np.concatenate([Ratio().score(s.windows) for s in sets])
    m = binary_metrics(want_labels, want_probs)
    queries = [q for i in (2, 3) for q in segment_queries(tracks[i], SPEC)]
    top1, n_seg = target_top1(queries, Ratio())
    assert 0 < m["positives"] < m["n"] and n_seg > 3  # the numbers below mean something
    assert set(row) == {"fold", "test", "test_recordings", "accuracy", "balanced_accuracy",
                        "f1", "target_top1", "majority_rate", "windows", "positives",
                        "segments", "train_windows", "epochs_run", "train_s"}
    assert row["fold"] == 2 and row["test"] == "fold 2"
    assert row["test_recordings"] == ["s1-r2", "s1-r3"]
    for key in ("accuracy", "balanced_accuracy", "f1"):
        assert row[key] == m[key]
    assert (row["windows"], row["positives"]) == (m["n"], m["positives"])
    assert (row["target_top1"], row["segments"]) == (top1, n_seg)
    assert row["majority_rate"] == majority_rate([s.labels for s in sets])
    assert row["train_windows"] is None and row["epochs_run"] is None
    assert row["train_s"] >= 0
    # the curves' sample: every window once, labels and scores kept together, the same each run
    assert labels.size == probs.size == m["n"]
    assert sorted(zip(labels, probs)) == sorted(zip(want_labels, want_probs))
    _, labels2, probs2 = fit_and_score(bench(tracks, {"ratio": Ratio()}, stride=2), unit)
    assert labels2.tolist() == labels.tolist() and probs2.tolist() == probs.tolist()


def test_a_trainable_classifier_is_fitted_on_the_training_part_only(tracks):
    learner = Learner()
    unit = FoldFit(0, "fold 1", (1, 2), (0,), "learner")
    row, _, probs = fit_and_score(bench(tracks, {"learner": learner}), unit)
    cfg = TrainConfig(seed=0)
    fit_sets = [sliding_windows(tracks[i], SPEC, cfg.stride) for i in (1, 2)]
    n_fit = sum(len(s) for s in fit_sets)
    positives = sum(int(s.labels.sum()) for s in fit_sets)
    assert learner.fits == [((n_fit, SPEC.window, SPEC.channels), positives)]
    assert np.all(probs == positives / n_fit)
    assert row["windows"] == len(sliding_windows(tracks[0], SPEC, 3))


def test_the_curve_sample_keeps_20000_windows():
    rec = make_recording(0, seconds=120, n_objects=6)
    big = tracks_of([rec])
    unit = FoldFit(0, "fold 1", (), (0,), "ratio")
    row, labels, probs = fit_and_score(bench(big, {"ratio": Ratio()}, stride=1), unit)
    assert row["windows"] > 20000 and labels.size == probs.size == 20000


def test_a_dwell_fold_reports_its_threshold_and_training_windows(tracks):
    unit = FoldFit(0, "s0", (2, 3), (0, 1), "dwell")
    row, _, _ = fit_and_score(bench(tracks, {}), unit)
    assert row["threshold_s"] > 0 and row["train_windows"] > 0
    assert row["epochs_run"] is None  # a baseline has no epochs


# --- the whole protocol ----------------------------------------------------------------------

def test_evaluate_refuses_before_any_work(tracks):
    learner = Learner()
    with pytest.raises(DatasetError) as e:
        evaluate(tracks, "kfold", ["ratio", "nearestgaze"], spec=SPEC, folds=2,
                 classifiers={"ratio": Ratio(), "learner": learner}, progress=False)
    assert str(e.value) == ("unknown model 'nearestgaze'; models are mindeye-net, midas-net, "
                            "dwell, ratio, learner")
    with pytest.raises(DatasetError, match="^unknown protocol 'lopo'; use kfold or loso$"):
        evaluate(tracks, "lopo", ["learner"], spec=SPEC, classifiers={"learner": learner},
                 progress=False)
    unlabelled = [replace(t, segments=[]) for t in tracks]
    with pytest.raises(DatasetError, match="^the dataset has no intent labels; nothing to "
                                           "evaluate against$"):
        evaluate(unlabelled, "kfold", ["learner"], spec=SPEC, folds=2,
                 classifiers={"learner": learner}, progress=False)
    assert learner.fits == []
    one_labelled = [tracks[0]] + unlabelled[1:]
    result, _ = evaluate(one_labelled, "kfold", ["learner"], spec=SPEC, folds=2,
                         classifiers={"learner": learner}, progress=False)
    assert len(learner.fits) == 2  # labels in one recording are enough


def test_loso_result_rows_means_curves_and_references(tracks, recs):
    result, curves = evaluate(tracks, "loso", ["ratio", "learner"], spec=SPEC, seed=4,
                              recordings=recs, classifiers={"ratio": Ratio(),
                                                            "learner": Learner()},
                              progress=False)
    assert result["protocol"] == "loso" and list(result["models"]) == ["ratio", "learner"]
    ratio = result["models"]["ratio"]
    rows = ratio["folds"]
    assert [(r["fold"], r["test"], r["test_recordings"]) for r in rows] == [
        (1, "s0", ["s0-r0", "s0-r1"]), (2, "s1", ["s1-r2", "s1-r3"])]
    for key in ("accuracy", "balanced_accuracy", "f1", "target_top1"):
        values = [r[key] for r in rows]
        assert ratio[key] == {"mean": pytest.approx(np.mean(values)),
                              "std": pytest.approx(np.std(values))}
        assert [ratio["per_subject"][s][key] for s in ("s0", "s1")] == values
    assert set(ratio["per_subject"]["s0"]) == {"accuracy", "balanced_accuracy", "f1",
                                               "target_top1"}
    assert set(ratio) == {"accuracy", "balanced_accuracy", "f1", "target_top1", "auc", "folds",
                          "per_subject"}
    labels, probs = curves["ratio"]
    assert labels.size == sum(r["windows"] for r in rows) == probs.size
    assert labels.sum() == sum(r["positives"] for r in rows)
    # the AUC of all folds' windows together (metrics.py's curve, checked against
    # scikit-learn in test_metrics_known_answers.py), not a mean of the folds' AUCs
    assert ratio["auc"] == auc(*roc_curve(labels, probs))
    assert result["models"]["learner"]["auc"] == auc(*roc_curve(*curves["learner"]))
    ref = result["reference"]
    ceilings = [target_top1_ceiling(tracks[:2]), target_top1_ceiling(tracks[2:])]
    assert ref["target_top1_ceiling"] == {"mean": pytest.approx(np.mean(ceilings)),
                                          "std": pytest.approx(np.std(ceilings))}
    majorities = [r["majority_rate"] for r in rows]
    assert majorities == [r["majority_rate"] for r in result["models"]["learner"]["folds"]]
    assert ref["majority_rate"] == {"mean": pytest.approx(np.mean(majorities)),
                                    "std": pytest.approx(np.std(majorities))}
    nearest = [nearest_median_gaze_top1(recs[:2])[0], nearest_median_gaze_top1(recs[2:])[0]]
    assert ref["nearest_median_gaze_top1"] == {"mean": pytest.approx(np.mean(nearest)),
                                               "std": pytest.approx(np.std(nearest))}
    settings = result["settings"]
    assert settings == {"folds": 2, "seed": 4, "eval_stride": 3, "spec": SPEC.to_dict(),
                        "train": settings["train"], "recordings": 4, "subjects": 2}
    assert settings["train"]["seed"] == 4  # the default TrainConfig takes the seed
    assert result["wall_s"] >= 0


def test_kfold_result_has_no_per_subject_table_nor_gaze_reference(tracks):
    cfg = TrainConfig(seed=9, stride=5)
    result, _ = evaluate(tracks, "kfold", ["ratio"], spec=SPEC, folds=2, seed=1, cfg=cfg,
                         eval_stride=4, classifiers={"ratio": Ratio()}, progress=False)
    entry = result["models"]["ratio"]
    assert "per_subject" not in entry and len(entry["folds"]) == 2
    assert [r["fold"] for r in entry["folds"]] == [1, 2]
    assert set(result["reference"]) == {"target_top1_ceiling", "majority_rate"}
    s = result["settings"]
    assert (s["folds"], s["seed"], s["eval_stride"], s["train"]["seed"], s["train"]["stride"]) \
        == (2, 1, 4, 9, 5)
    held_out = [i for r in entry["folds"] for i in r["test_recordings"]]
    assert sorted(held_out) == sorted(t.recording_id for t in tracks)
    assert sum(r["windows"] for r in entry["folds"]) == sum(
        len(sliding_windows(t, SPEC, 4)) for t in tracks)


@pytest.fixture(autouse=True)
def _one_thread():
    """Overrides the intent tests' torch thread setting: nothing here trains a network, and
    not importing torch keeps each run (mutmut's included) a few seconds."""


def test_nearest_median_gaze_measures_both_axes_and_goes_on_after_a_gazeless_segment():
    # centres (50, 45) and (10, 65); the gaze at x = 30 is as far from both on x
    stacked = [(1, [0, 40, 100, 50]), (2, [0, 60, 20, 70])]
    t, y = [1.5, 2.0, 3.5, 4.0], [44, 46, 64, 66]
    segs = [IntentSegment(1, 0, 2 * S), IntentSegment(2, 0, 4 * S)]
    rec = gaze_recording(t, [30] * 4, y, stacked, segs)
    assert nearest_median_gaze_top1([rec]) == (1.0, 2)
    # the first segment has no valid gaze: a miss, and the next one is still scored
    rec = gaze_recording(t, [30] * 4, y, stacked, segs, valid=[0, 0, 1, 1])
    assert nearest_median_gaze_top1([rec]) == (0.5, 2)


def test_nearest_median_gaze_window_starts_exactly_last_s_before_the_end():
    seg = IntentSegment(1, 0, 2 * S)
    t_ns = np.array([S - 1, S, 2 * S], np.int64)  # 1 ns before the window, its start, its end
    # the median of the two inside is halfway (25 px), a tie the lower id wins; with the
    # sample before the window it would be 45 px (object 2), without the start's 5 px too
    for x in ([45, 45, 5], [45, 5, 45]):
        rec = gaze_recording([0, 0, 0], x, [5] * 3, BOXES, [seg])
        rec.gaze.t_ns[:] = t_ns
        assert nearest_median_gaze_top1([rec]) == (1.0, 1)


def test_evaluate_defaults_and_its_progress_bar(tracks, capsys):
    ratio = {"ratio": Ratio()}
    with pytest.raises(DatasetError, match="^5-fold needs at least 5 recordings"):
        evaluate(tracks, "kfold", ["ratio"], spec=SPEC, classifiers=ratio, progress=False)
    result, _ = evaluate(tracks, "kfold", ["ratio"], spec=SPEC, folds=2, classifiers=ratio)
    assert result["settings"]["seed"] == 0 and result["settings"]["eval_stride"] == 3
    names = [[tracks[i].recording_id for i in te] for _, _, te in kfold_splits(tracks, 2, 0)]
    assert [r["test_recordings"] for r in result["models"]["ratio"]["folds"]] == names
    bar = capsys.readouterr().err  # progress is on by default, on stderr
    assert "kfold: 100%" in bar and "2/2" in bar and "fit/s" in bar and "fold 2: done" in bar
    result, _ = evaluate(tracks, "kfold", ["ratio"], spec=SPEC, folds=2, seed=1,
                         classifiers=ratio, progress=False)
    names = [[tracks[i].recording_id for i in te] for _, _, te in kfold_splits(tracks, 2, 1)]
    assert [r["test_recordings"] for r in result["models"]["ratio"]["folds"]] == names
    assert capsys.readouterr().err == ""


def test_the_times_reported_are_of_the_fit_and_the_run_to_their_precision(tracks):
    """train_s is the fit's time in hundredths, wall_s the run's in tenths: each no more than
    the time the call took (a sum of clock readings instead of a difference is hours)."""
    import time

    unit = FoldFit(0, "fold 1", (1, 2), (0,), "learner")
    started = time.perf_counter()
    row, _, _ = fit_and_score(bench(tracks, {"learner": Learner()}), unit)
    took = time.perf_counter() - started
    assert isinstance(row["train_s"], float) and 0 <= row["train_s"] <= took + 0.01
    assert row["train_s"] == round(row["train_s"], 2)
    started = time.perf_counter()
    result, _ = evaluate(tracks, "kfold", ["learner"], spec=SPEC, folds=2,
                         classifiers={"learner": Learner()}, progress=False)
    took = time.perf_counter() - started
    assert isinstance(result["wall_s"], float) and 0 <= result["wall_s"] <= took + 0.1
    assert result["wall_s"] == round(result["wall_s"], 1)


def test_a_fold_without_test_recordings_scores_nothing(tracks):
    row, labels, probs = fit_and_score(bench(tracks, {"ratio": Ratio()}),
                                       FoldFit(0, "empty", (0, 1), (), "ratio"))
    assert (row["windows"], row["positives"], row["segments"], row["test_recordings"]) == (
        0, 0, 0, [])
    assert labels.shape == probs.shape == (0,)


def test_a_callers_classifier_under_a_baselines_name_is_scored_as_it_is(tracks):
    """The caller's classifier wins over the built-in model of the same name: nothing is
    trained, so there is no threshold nor training to report."""
    row, _, _ = fit_and_score(bench(tracks, {"dwell": Ratio()}),
                              FoldFit(0, "fold 1", (1, 2), (0,), "dwell"))
    assert "threshold_s" not in row and row["train_windows"] is None
    assert row["windows"] == len(sliding_windows(tracks[0], SPEC, 3))
