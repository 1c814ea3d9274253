"""The observing trigger: which objects count as intended, from graded or 0/1 probabilities."""

from mindeye_kit.session.trigger import IntentTrigger

LABELS = {1: "apple", 2: "bowl", 3: "kettle"}
DT = int(1e9 / 30)  # scores arrive at the classifier's 30 Hz


def feed(trigger, timeline, t0=0):
    """timeline = [(seconds, {object id: p}), ...]; returns the time after the last score."""
    t = t0
    for seconds, scores in timeline:
        for _ in range(int(round(seconds * 30))):
            trigger.update(t, scores, LABELS)
            t += DT
    return t


def test_a_glance_that_lifts_a_distractor_a_little_does_not_join():
    trigger = IntentTrigger(threshold=0.5, hold_s=0.25, settle_s=2.0)
    feed(trigger, [(0.5, {2: 0.6}), (0.5, {3: 0.65}), (0.2, {2: 0.1, 3: 0.1})])
    assert trigger.sequence == []


def test_a_sure_dwell_joins_quickly_in_gaze_order():
    trigger = IntentTrigger(threshold=0.5, hold_s=0.25, settle_s=2.0)
    t = feed(trigger, [(0.5, {2: 0.6}), (0.4, {1: 0.9, 2: 0.3})])
    assert [o.label for o in trigger.sequence] == ["apple"]
    t = feed(trigger, [(0.6, {1: 0.2, 3: 0.92})], t)
    assert trigger.labels() == ["apple", "kettle"]
    assert not trigger.ready(t)
    assert trigger.ready(t + int(2.1e9))


def test_a_zero_one_classifier_joins_after_the_hold():
    trigger = IntentTrigger(threshold=0.5, hold_s=0.25)
    feed(trigger, [(0.2, {1: 1.0})])
    assert trigger.sequence == []
    feed(trigger, [(0.1, {1: 1.0})], int(0.2e9))
    assert trigger.labels() == ["apple"]


def test_an_object_with_little_evidence_is_left_out_against_a_strong_one():
    trigger = IntentTrigger(threshold=0.5, hold_s=0.25, relative=0.25)
    # the bowl just makes it (0.4 s at p = 0.95); the user then dwells on the apple for 3 s
    feed(trigger, [(0.4, {2: 0.95}), (3.0, {1: 0.95, 2: 0.2})])
    assert [o.label for o in trigger.sequence] == ["bowl", "apple"]
    assert trigger.labels() == ["apple"]
    # two objects dwelt on alike both stay, in gaze order
    even = IntentTrigger(threshold=0.5, hold_s=0.25)
    feed(even, [(1.0, {3: 0.9}), (1.0, {1: 0.9, 3: 0.2})])
    assert even.labels() == ["kettle", "apple"]


def test_a_first_look_around_does_not_end_observing_before_the_targets():
    # the first look lifts three distractors just enough to join; then the user dwells on the
    # kettle and the cup (id 4) they mean
    trigger = IntentTrigger(threshold=0.5, hold_s=0.25, settle_s=2.0, max_objects=3)
    labels = {**LABELS, 4: "cup"}
    t = 0
    for seconds, scores in [(0.4, {1: 0.9}), (0.4, {2: 0.9}), (0.4, {3: 0.9}),
                            (1.5, {3: 0.92}), (1.5, {4: 0.92}), (2.1, {4: 0.2})]:
        for _ in range(int(round(seconds * 30))):
            trigger.update(t, scores, labels)
            t += DT
        if seconds == 0.4 and scores.get(3):
            assert len(trigger.sequence) == 3 and not trigger.ready(t)
    assert trigger.ready(t)
    assert [o.label for o in trigger.sequence] == ["apple", "bowl", "kettle", "cup"]
    assert trigger.labels()[-2:] == ["kettle", "cup"] and len(trigger.labels()) == 3
