"""The online scorer gives the offline path's probabilities on the same data, with objects
coming and going, and its state stays bounded."""

import numpy as np
import pytest

from mindeye_kit.gaze.windows import WindowSpec, recording_tracks, sliding_windows
from mindeye_kit.intent.checkpoint import classifier_from_checkpoint
from mindeye_kit.intent.online import OnlineIntentScorer
from mindeye_kit.intent.training import TrainConfig, train
from mindeye_kit.types import GazeSample, TrackedObject


def replay_online(rec, scorer, tracks):
    """Feed the recording as a live session would: object updates, then gaze samples."""
    ob = rec.objects
    times = np.unique(ob.t_ns)
    ui = 0
    out = {}
    sizes = []
    for i in range(len(rec.gaze)):
        t = int(rec.gaze.t_ns[i])
        while ui < len(times) and times[ui] <= t:
            tu = int(times[ui])
            current = {}
            for r in np.flatnonzero(ob.t_ns <= tu):
                current[int(ob.object_id[r])] = ob.box[r]
            scorer.update_objects([TrackedObject(k, "o", tuple(b), 1.0, tu)
                                   for k, b in current.items() if np.isfinite(b).all()], t_ns=tu)
            ui += 1
        k_before = scorer._k
        probs = scorer.push_gaze(GazeSample(t, float(rec.gaze.x[i]), float(rec.gaze.y[i])))
        if scorer._k != k_before:
            out[int(tracks.t_ns[scorer._k - 1])] = probs
        sizes.append(sum(len(s.history) for s in scorer._objects.values()))
    return out, sizes


@pytest.mark.parametrize("model,features,valid_share", [
    ("mindeye-net", "paper", 1.0), ("dwell", "paper", 1.0), ("mindeye-net", "paper+offset", 1.0),
    ("mindeye-net", "paper+offset", 0.2)])  # 0.2: most samples lost, as on GAIPAT
def test_online_equals_offline_with_objects_coming_and_going(recording_factory, model, features,
                                                             valid_share):
    spec = WindowSpec(features=features)
    rec = recording_factory(7, seconds=25, moving=True, drop_object_at_s=9.0,
                            valid_share=valid_share)
    tracks = recording_tracks(rec, spec)
    clf = classifier_from_checkpoint(train(model, [tracks], spec, TrainConfig(epochs=1),
                                           progress=False))
    ws = sliding_windows(tracks, spec, stride=1)
    offline = {}
    for t, oid, p in zip(ws.t_ns, ws.object_id, clf.score(ws.windows)):
        offline.setdefault(int(t), {})[int(oid)] = float(p)
    scorer = OnlineIntentScorer(clf, scene_size=rec.scene_size)
    online, sizes = replay_online(rec, scorer, tracks)
    assert len(online) == tracks.n
    compared = 0
    for t, probs in online.items():
        expected = offline.get(t, {})
        assert set(expected) <= set(probs)
        for oid, p in probs.items():
            assert p == pytest.approx(expected.get(oid, 0.0), abs=1e-5)
            compared += oid in expected
    assert compared > 1000
    # Object 3 is gone from 9 s to 14 s: no probability then, and it is scored again after.
    t0 = int(rec.gaze.t_ns[0])
    gone = [p for t, p in online.items() if t0 + 9.1e9 < t < t0 + 13.9e9]
    assert gone and all(3 not in p for p in gone)
    late = [p.get(3, 0.0) for t, p in online.items() if t > t0 + 16e9]
    assert any(v > 0 for v in late)
    assert max(sizes) <= 2 * 3  # box histories stay short: bounded state


def test_gone_objects_are_forgotten(recording_factory):
    from mindeye_kit.intent.dwell import DwellClassifier

    scorer = OnlineIntentScorer(DwellClassifier(), scene_size=(640, 480))
    scorer.update_objects([TrackedObject(k, "o", (0, 0, 10, 10), 1.0, 0) for k in (1, 2)])
    for i in range(30):
        scorer.push_gaze(GazeSample(i * 10_000_000, 5.0, 5.0))
        if i == 10:
            scorer.update_objects([TrackedObject(1, "o", (0, 0, 10, 10), 1.0, i * 10_000_000)])
    assert scorer.tracked == [1]
    assert set(scorer.push_gaze(GazeSample(400_000_000, 5.0, 5.0))) == {1}


def test_online_scorer_ignores_out_of_order_samples(recording_factory):
    from mindeye_kit.intent.dwell import DwellClassifier

    scorer = OnlineIntentScorer(DwellClassifier(), scene_size=(640, 480))
    scorer.update_objects([TrackedObject(1, "cup", (0, 0, 10, 10), 1.0, 0)])
    scorer.push_gaze(GazeSample(1_000_000_000, 5.0, 5.0))
    k = scorer._k
    assert scorer.push_gaze(GazeSample(900_000_000, 5.0, 5.0)) == {1: 0.0}
    assert scorer._k == k
