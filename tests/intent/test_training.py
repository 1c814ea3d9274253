"""Training: it learns, it is deterministic under a seed, the split is by recording, and the
checkpoint round-trips and refuses what is not its own."""

import numpy as np
import pytest
import torch

from mindeye_kit.gaze.windows import WindowSpec, recording_tracks, segment_queries, sliding_windows
from mindeye_kit.intent.checkpoint import (CheckpointError, load_checkpoint, load_classifier,
                                           save_checkpoint)
from mindeye_kit.intent.metrics import binary_metrics, target_top1
from mindeye_kit.intent.training import TrainConfig, split_by_recording, train

SPEC = WindowSpec()


@pytest.fixture(scope="module")
def tracks(recording_factory):
    return [recording_tracks(recording_factory(s, seconds=30, subject=f"s{s % 2}"), SPEC)
            for s in range(5)]


def test_mindeye_net_learns_intent_on_held_out_recording(tracks):
    ckpt = train("mindeye-net", tracks[:4], SPEC, TrainConfig(epochs=2, seed=0), progress=False)
    from mindeye_kit.intent.checkpoint import classifier_from_checkpoint

    clf = classifier_from_checkpoint(ckpt)
    test = sliding_windows(tracks[4], SPEC, 3)
    m = binary_metrics(test.labels, clf.score(test.windows))
    assert m["balanced_accuracy"] > 0.8
    top1, n = target_top1(segment_queries(tracks[4], SPEC), clf)
    assert n > 3 and top1 >= 0.75


def test_training_is_deterministic_under_a_seed(tracks):
    cfg = TrainConfig(epochs=1, seed=3, max_train_windows=800)
    a = train("midas-net", tracks[:3], SPEC, cfg, progress=False)
    b = train("midas-net", tracks[:3], SPEC, cfg, progress=False)
    c = train("midas-net", tracks[:3], SPEC, TrainConfig(epochs=1, seed=4, max_train_windows=800),
              progress=False)
    for k in a.state_dict:
        assert torch.equal(a.state_dict[k], b.state_dict[k])
    assert any(not torch.equal(a.state_dict[k], c.state_dict[k]) for k in a.state_dict)


def test_validation_split_is_by_recording(tracks):
    tr, va = split_by_recording(5, 0.15, np.random.default_rng(0))
    assert len(va) == 1 and set(tr) | set(va) == set(range(5)) and not set(tr) & set(va)
    ckpt = train("dwell", tracks[:4], SPEC, TrainConfig(seed=0), progress=False)
    assert not set(ckpt.trained_on["recordings"]) & set(ckpt.trained_on["validation"])


def test_checkpoint_round_trip_holds_what_the_issue_asks(tracks, tmp_path):
    ckpt = train("midas-net", tracks[:3], SPEC, TrainConfig(epochs=1, max_train_windows=500),
                 progress=False)
    path = save_checkpoint(ckpt, tmp_path / "m.pt")
    back = load_checkpoint(path, "midas-net")
    assert back.spec.rate_hz == 30.0 and back.spec.window == 30
    assert back.config["hidden_size"] == 32
    assert len(back.normalisation["mean"]) == 3 and "val_loss" in back.metrics
    clf = load_classifier(path, "midas-net")
    w = sliding_windows(tracks[3], SPEC, 9).windows[:20]
    from mindeye_kit.intent.checkpoint import classifier_from_checkpoint

    np.testing.assert_allclose(clf.score(w), classifier_from_checkpoint(ckpt).score(w), atol=1e-6)


def test_bad_checkpoints_are_refused_with_the_path_and_how_to_make_one(tracks, tmp_path):
    missing = tmp_path / "nope.pt"
    with pytest.raises(CheckpointError, match=r"no intent checkpoint at .*nope\.pt.*mindeye train"):
        load_checkpoint(missing, "mindeye-net")
    corrupt = tmp_path / "corrupt.pt"
    corrupt.write_bytes(b"\x00not a checkpoint")
    with pytest.raises(CheckpointError, match=r"corrupt\.pt is not a readable.*mindeye train"):
        load_checkpoint(corrupt)
    ckpt = train("dwell", tracks[:2], SPEC, TrainConfig(), progress=False)
    path = save_checkpoint(ckpt, tmp_path / "dwell.pt")
    with pytest.raises(CheckpointError, match="is a dwell checkpoint, not mindeye-net"):
        load_checkpoint(path, "mindeye-net")
    data = torch.load(path, weights_only=True)
    data["version"] = 99
    torch.save(data, tmp_path / "v99.pt")
    with pytest.raises(CheckpointError, match="format version 99"):
        load_checkpoint(tmp_path / "v99.pt")


def test_balance_moves_the_operating_point_towards_the_intent_class(tracks):
    from mindeye_kit.intent.checkpoint import classifier_from_checkpoint

    test = sliding_windows(tracks[4], SPEC, 3)
    rates = []
    for balance in (False, True):
        cfg = TrainConfig(epochs=1, seed=0, max_train_windows=1500, balance=balance)
        clf = classifier_from_checkpoint(train("midas-net", tracks[:4], SPEC, cfg, progress=False))
        rates.append(float((clf.score(test.windows) > 0.5).mean()))
    assert rates[1] > rates[0]


def test_sub_sample_keeps_every_contested_window_and_the_prior_offset_restores_the_rate(tracks):
    from mindeye_kit.intent.training import _subsample, prior_logit_offset, windows_for

    ws = windows_for(tracks[:4], SPEC, 3)
    ends = {(r, t) for r, t, y in zip(ws.recording, ws.t_ns, ws.labels) if y}
    rivals = sum((r, t) in ends for r, t in zip(ws.recording, ws.t_ns))
    limit = rivals * 3 // 2 + 2  # room for every contested window in 2/3 of the budget
    assert limit < len(ws)
    sub = _subsample(ws, limit, np.random.default_rng(0))
    assert len(sub) == limit
    assert sub.labels.sum() == ws.labels.sum()  # no positive is dropped
    assert sum((r, t) in ends for r, t in zip(sub.recording, sub.t_ns)) == rivals
    # With a smaller budget, easy negatives still get their third.
    small = _subsample(ws, 300, np.random.default_rng(0))
    assert sum((r, t) not in ends for r, t in zip(small.recording, small.t_ns)) == 100
    # The offset moves a logit learnt at the sampled rate back to the full rate.
    full, sampled = float(ws.labels.mean()), float(sub.labels.mean())
    assert sampled > full
    logit = np.log(sampled / (1 - sampled)) + prior_logit_offset(full, sampled)
    assert 1 / (1 + np.exp(-logit)) == pytest.approx(full)


def test_trained_checkpoint_records_the_prior_offset_and_applies_it(tracks):
    from mindeye_kit.intent.checkpoint import classifier_from_checkpoint

    cfg = TrainConfig(epochs=1, seed=0, max_train_windows=1500)
    ckpt = train("midas-net", tracks[:4], SPEC, cfg, progress=False)
    offset = ckpt.normalisation["logit_offset"]
    assert offset < 0  # the sub-sample holds more positives than the full set
    clf = classifier_from_checkpoint(ckpt)
    test = sliding_windows(tracks[4], SPEC, 3)
    with_offset = clf.score(test.windows)
    clf.logit_offset = 0.0
    assert (clf.score(test.windows) > with_offset).all()
    balanced = train("midas-net", tracks[:4], SPEC, TrainConfig(epochs=1, seed=0,
                     max_train_windows=1500, balance=True), progress=False)
    assert balanced.normalisation["logit_offset"] == 0.0


def test_contest_groups_hold_the_rivals_of_each_intent_moment():
    from mindeye_kit.gaze.windows import WindowSet
    from mindeye_kit.intent.training import contest_groups

    # Three window ends in recording 0 (t = 1, 2, 3) and one in recording 1 (t = 2).
    rec = np.array([0, 0, 0, 0, 0, 0, 1, 1])
    t = np.array([1, 1, 2, 2, 2, 3, 2, 2])
    y = np.array([1, 0, 0, 0, 0, 0, 1, 1], np.uint8)
    ws = WindowSet(np.zeros((8, 4, 3), np.float32), y, np.arange(8), t, rec, ["a", "b"])
    groups, positive = contest_groups(ws, size=3)
    # Only the ends with an intent window are groups; t = 2 of recording 0 is not one.
    assert groups.tolist() == [[0, 1, -1], [6, 7, -1]]
    assert positive.tolist() == [[True, False, False], [True, True, False]]
    # With a rank span of 1 ns, only ends that close to a segment's end stay groups: the
    # intent window at t = 1 ends its segment there, those of recording 1 end theirs at 5.
    ends = np.array([1, 0, 0, 0, 0, 0, 5, 5])
    ws = WindowSet(ws.windows, y, ws.object_id, t, rec, ["a", "b"], ends)
    groups, positive = contest_groups(ws, size=3, span_s=1e-9)
    assert groups.tolist() == [[0, 1, -1]] and positive.tolist() == [[True, False, False]]


def test_rank_weight_trains_a_model_that_still_finds_the_target(tracks):
    from mindeye_kit.intent.checkpoint import classifier_from_checkpoint

    plain = train("mindeye-net", tracks[:4], SPEC, TrainConfig(epochs=2, seed=0), progress=False)
    ranked = train("mindeye-net", tracks[:4], SPEC, TrainConfig(epochs=2, seed=0, rank_weight=1.0),
                   progress=False)
    assert ranked.metrics["history"][0]["train_loss"] > plain.metrics["history"][0]["train_loss"]
    assert ranked.trained_on["config"]["rank_weight"] == 1.0
    top1, n = target_top1(segment_queries(tracks[4], SPEC), classifier_from_checkpoint(ranked))
    assert n > 3 and top1 >= 0.75


def test_top1_ceiling_counts_targets_that_share_their_end(tracks):
    from dataclasses import replace

    from mindeye_kit.intent.evaluation import target_top1_ceiling

    assert target_top1_ceiling(tracks) == 1.0  # one target per segment end
    oid, start, end = tracks[0].segments[0]
    doubled = replace(tracks[0], segments=[*tracks[0].segments, (oid + 1, start, end)])
    n = sum(len(t.segments) for t in tracks) + 1
    assert target_top1_ceiling([doubled, *tracks[1:]]) == pytest.approx((n - 1) / n)


def test_an_offset_checkpoint_round_trips_with_its_feature_set(recording_factory, tmp_path):
    from mindeye_kit.intent.online import OnlineIntentScorer

    spec = WindowSpec(features="paper+offset")
    tracks = [recording_tracks(recording_factory(s, seconds=20), spec) for s in range(3)]
    assert tracks[0].features.shape[-1] == 6
    ckpt = train("mindeye-net", tracks[:2], spec, TrainConfig(epochs=1, max_train_windows=500),
                 progress=False)
    path = save_checkpoint(ckpt, tmp_path / "offset.pt")
    clf = load_classifier(path, "mindeye-net")
    assert clf.spec.features == "paper+offset" and len(ckpt.normalisation["mean"]) == 6
    w = sliding_windows(tracks[2], spec, 9).windows[:20]
    assert clf.score(w).shape == (20,)
    scorer = OnlineIntentScorer(clf, scene_size=(640, 480))
    assert scorer.spec.channels == 6


def test_a_label_span_leaves_out_the_early_intent_windows_only():
    """--label-span: intent windows more than the span before their segment's end are left
    out of training; the rivals at those moments and every other window stay."""
    from mindeye_kit.gaze.windows import WindowSet
    from mindeye_kit.intent.training import within_label_span

    t = np.array([1, 1, 5, 5, 9, 9]) * 100_000_000  # ends at 0.1, 0.5 and 0.9 s
    y = np.array([1, 0, 1, 0, 1, 0], np.uint8)
    ends = np.array([10, 0, 10, 0, 10, 0]) * 100_000_000  # one segment, ending at 1.0 s
    ws = WindowSet(np.zeros((6, 4, 3), np.float32), y, np.arange(6), t, np.zeros(6, int),
                   ["a"], ends)
    kept = within_label_span(ws, 0.6)
    assert kept.object_id.tolist() == [1, 2, 3, 4, 5]  # the intent window at 0.1 s is out
    assert within_label_span(ws, None) is ws
    with pytest.raises(ValueError, match="segment ends"):
        within_label_span(WindowSet(ws.windows, y, ws.object_id, t, ws.recording, ["a"]), 0.6)


def test_a_label_span_is_recorded_and_trains_on_fewer_positives(tracks):
    cfg = TrainConfig(epochs=1, seed=0, max_train_windows=0)
    whole = train("dwell", tracks[:4], SPEC, cfg, progress=False)
    late = train("dwell", tracks[:4], SPEC, TrainConfig(epochs=1, seed=0, max_train_windows=0,
                                                        label_span_s=0.3), progress=False)
    assert late.trained_on["config"]["label_span_s"] == 0.3
    assert 0 < late.trained_on["train_positives"] < whole.trained_on["train_positives"]


def test_an_extra_share_fixes_how_much_of_the_sub_sample_the_extra_recordings_fill(tracks):
    """--extra-share: the synthetic set beside real gaze fills only its share of the training
    and validation sub-samples, whatever its size; without a share, one pool as before."""
    big = tracks[:4]
    extra_ids = frozenset(t.recording_id for t in big[:3])  # 3 of 4 recordings: the large set
    cfg = dict(epochs=1, seed=0, max_train_windows=400, val_fraction=0.0)
    pooled = train("dwell", big, SPEC, TrainConfig(**cfg), progress=False, extra_ids=extra_ids)
    shared = train("dwell", big, SPEC, TrainConfig(**cfg, extra_share=0.25), progress=False,
                   extra_ids=extra_ids)
    assert shared.trained_on["train_windows"] == 400
    assert shared.trained_on["train_windows_extra"] == 100
    assert pooled.trained_on["train_windows_extra"] > 250  # the larger set fills a pool
    assert shared.trained_on["config"]["extra_share"] == 0.25
    for share, extra_windows in ((0.0, 0), (1.0, 400)):  # all from one side, none from the other
        ckpt = train("dwell", big, SPEC, TrainConfig(**cfg, extra_share=share), progress=False,
                     extra_ids=extra_ids)
        assert ckpt.trained_on["train_windows"] == 400
        assert ckpt.trained_on["train_windows_extra"] == extra_windows
    with pytest.raises(ValueError, match="extra_share"):
        train("dwell", big, SPEC, TrainConfig(**cfg, extra_share=1.5), progress=False,
              extra_ids=extra_ids)


def test_the_prior_of_a_shared_sub_sample_is_the_mixture_of_its_parts():
    from mindeye_kit.gaze.windows import WindowSet
    from mindeye_kit.intent.training import mixed_positive_rate

    y = np.array([1, 0, 0, 0, 1, 1, 0, 0], np.uint8)  # real: 1/4 intent; extra: 2/4
    ws = WindowSet(np.zeros((8, 4, 3), np.float32), y, np.arange(8), np.arange(8),
                   np.array([0] * 4 + [1] * 4), ["real", "synth"])
    extra = np.array([False] * 4 + [True] * 4)
    assert mixed_positive_rate(ws, extra, None) == pytest.approx(3 / 8)
    assert mixed_positive_rate(ws, extra, 0.2) == pytest.approx(0.2 * 0.5 + 0.8 * 0.25)
