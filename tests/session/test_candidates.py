"""Which candidates a new attempt asks after rejections (machine.next_candidates)."""

from mindeye_kit.session.machine import next_candidates
from mindeye_kit.types import Intention

RANKED = [Intention("boil water in the kettle", ("kettle",)),
          Intention("pour hot water from the kettle", ("kettle",)),
          Intention("eat the apple", ("apple",)),
          Intention("pick up the kettle", ("kettle",)),
          Intention("pour from the kettle", ("kettle",)),
          Intention("bring me the apple", ("apple",)),
          Intention("put the kettle next to the apple", ("kettle", "apple"))]


def test_the_first_attempt_asks_the_top_three():
    assert next_candidates(RANKED, set(), {}, 3) == RANKED[:3]


def test_objects_the_user_kept_rejecting_come_after_the_others():
    rejected = {c.text for c in RANKED[:3]}
    sets = {frozenset({"kettle"}): 2, frozenset({"apple"}): 1}
    asked = [c.text for c in next_candidates(RANKED, rejected, sets, 3)]
    assert asked == ["put the kettle next to the apple", "bring me the apple",
                     "pick up the kettle"]


def test_a_rejected_candidate_comes_back_only_when_nothing_new_is_left():
    only = RANKED[:2]
    rejected = {only[0].text}
    asked = next_candidates(only, rejected, {frozenset({"kettle"}): 1}, 3)
    assert asked == [only[1], only[0]]
