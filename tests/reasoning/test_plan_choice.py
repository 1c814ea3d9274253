"""Plan choice for scoring LLMs (plan_candidates): the prior from the skill declarations picks
the call that does each of the paper's tasks, whatever an indifferent or biased model says."""

import pytest

from mindeye_kit.reasoning.plan_candidates import (choose_plan, declared_prior, intention_verb,
                                                   skill_verbs)
from mindeye_kit.robot.skills import STANDARD_SKILLS
from mindeye_kit.types import Intention, PlanStep

SKILLS = {s.name: s for s in STANDARD_SKILLS}


class Indifferent:
    def score(self, messages, continuations):
        return [0.0] * len(continuations)


class Biased:
    """Likes one skill's calls by a margin, as the 135M model liked toggle() and locate()."""

    def __init__(self, favourite, margin=1.5):
        self.favourite, self.margin = favourite, margin

    def score(self, messages, continuations):
        return [self.margin if c.startswith(self.favourite + "(") else 0.0 for c in continuations]


CASES = [
    ("bring me the banana", ("banana",), ["banana", "bowl"], ("place", ("banana", "handover"))),
    ("give me the cup", ("cup",), ["cup"], ("place", ("cup", "handover"))),
    ("put the apple into the box", ("apple", "box"), ["apple", "box", "kettle"],
     ("place", ("apple", "box"))),
    ("pour water from the bottle into the mug", ("bottle", "mug"), ["bottle", "mug"],
     ("pour", ("bottle", "mug"))),
    ("water the potted plant with the watering can", ("potted plant", "watering can"),
     ["potted plant", "watering can", "bowl"], ("water", ("potted plant",))),
    ("flip the light switch", ("light switch",), ["light switch", "box"],
     ("toggle", ("light switch",))),
    ("press the light switch to turn the light on or off", ("light switch",), ["light switch"],
     ("toggle", ("light switch",))),
]


@pytest.mark.parametrize("llm", [Indifferent(), Biased("toggle"), Biased("water"),
                                 Biased("move_to")], ids=["indifferent", "toggle", "water",
                                                          "move_to"])
@pytest.mark.parametrize("text, involved, scene, main", CASES, ids=[c[0] for c in CASES])
def test_the_main_call_does_the_task(llm, text, involved, scene, main):
    plan = choose_plan(llm, Intention(text, involved), STANDARD_SKILLS, scene)
    calls = [(s.skill, tuple(s.args.values())) for s in plan.steps]
    assert main in calls, calls
    if main[0] in ("place", "pour"):  # the held object is picked up first
        assert ("grasp", (main[1][0],)) in calls[: calls.index(main)]


def test_verbs_of_the_same_action_and_the_skill_they_name():
    assert intention_verb("Please bring me the apple") == "bring"
    assert "press" in skill_verbs(SKILLS["toggle"])
    assert "put" in skill_verbs(SKILLS["place"])
    assert skill_verbs(SKILLS["water"]) == {"water"}  # "Composite: grasp ..." names no verb


def test_an_argument_of_the_wrong_kind_costs():
    apple = Intention("flip the apple", ("apple",))
    switch = Intention("flip the light switch", ("light switch",))
    on_apple = declared_prior(PlanStep("toggle", {"object": "apple"}), SKILLS["toggle"], apple)
    on_switch = declared_prior(PlanStep("toggle", {"object": "light switch"}), SKILLS["toggle"],
                               switch)
    assert on_switch > on_apple


class LikesWord:
    def __init__(self, word, margin=1.5):
        self.word, self.margin = word, margin

    def score(self, messages, continuations):
        return [self.margin if self.word in c else 0.0 for c in continuations]


def test_the_main_call_acts_on_the_intentions_direct_object():
    # a kettle has an on switch too, but "turn on the light switch with the kettle" is about
    # the light switch; the 135M model liked toggle(kettle)
    intention = Intention("turn on the light switch with the kettle", ("light switch", "kettle"))
    plan = choose_plan(LikesWord("kettle"), intention, STANDARD_SKILLS,
                       ["box", "kettle", "light switch"])
    calls = [(s.skill, tuple(s.args.values())) for s in plan.steps]
    assert ("toggle", ("light switch",)) in calls, calls
