"""infer_intentions: the chat path, the scoring path, and bad input."""

import pytest

from mindeye_kit.errors import MindeyeError, NoIntentionFound
from mindeye_kit.reasoning import gaze_order_labels, infer_intentions
from mindeye_kit.reasoning.affordances import candidate_intentions
from mindeye_kit.types import LlmReply


class ChatOnly:
    name = "chat-only"

    def __init__(self, text):
        self.text = text
        self.sent = []

    def chat(self, messages, *, max_tokens=512, temperature=0.0):
        self.sent.append(messages)
        return LlmReply(text=self.text, reasoning="thought about it")


class WordScorer(ChatOnly):
    """Scores by a visible rule (continuations with the word are likelier), so the ranking
    can be checked."""

    def __init__(self, word):
        super().__init__("unused")
        self.word = word

    def score(self, messages, continuations):
        self.sent.append(messages)
        return [0.0 if self.word in c else -50.0 for c in continuations]


def test_labels_keep_gaze_order_without_repeats():
    assert gaze_order_labels(["kettle", " cup ", "Kettle", "", "cup"]) == ["kettle", "cup"]


@pytest.mark.parametrize("objects", [[], ["", "  "]])
def test_an_empty_object_list_is_a_clear_error(objects):
    with pytest.raises(MindeyeError, match="no objects to infer an intention from"):
        infer_intentions(ChatOnly("1. Pour"), objects)


def test_chat_path_parses_and_keeps_reasoning():
    llm = ChatOnly("1. Pour water from the kettle into the cup\n2. Make tea")
    result = infer_intentions(llm, ["kettle", "cup"])
    assert result.method == "chat" and result.reasoning == "thought about it"
    assert [i.text for i in result.intentions] == ["Pour water from the kettle into the cup",
                                                   "Make tea"]


def test_no_intention_in_the_reply():
    with pytest.raises(NoIntentionFound, match="no intention found"):
        infer_intentions(ChatOnly("Hmm."), ["kettle", "cup"])


def test_scoring_llms_rank_affordance_candidates_with_the_paper_prompt():
    llm = WordScorer("boil")
    result = infer_intentions(llm, ["kettle", "cup"])
    assert result.method == "score" and len(result.intentions) == 3
    assert llm.sent[0][1].content.startswith("When the user looks at kettle, cup, etc.")
    assert result.intentions[0].text == "boil water in the kettle"
    scores = [i.score for i in result.candidates]
    assert scores == sorted(scores, reverse=True)
    # with the LLM indifferent, the knowledge base's own order decides: pairs first
    flat = infer_intentions(WordScorer("nothing matches this"), ["kettle", "cup"])
    assert flat.intentions[0].text == "pour water from the kettle into the cup"
    # the three asked about start differently ("turn on"/"turn off" would not both be asked)
    heads = {" ".join(i.text.split()[:2]) for i in result.intentions}
    assert len(heads) == 3
    assert all(set(i.objects) <= {"kettle", "cup"} for i in result.intentions)


def test_candidates_follow_gaze_order_and_know_unknown_objects():
    texts = [c.text for c in candidate_intentions(["kettle", "cup"])]
    assert "pour water from the kettle into the cup" in texts
    assert "pour water from the cup into the kettle" not in texts
    assert [c.text for c in candidate_intentions(["gizmo"])] == ["bring me the gizmo",
                                                                "pick up the gizmo"]


def test_a_pair_looked_at_the_other_way_round_is_still_offered_before_single_uses():
    # the user glanced at the box before the apple it means to put into it
    texts = [c.text for c in candidate_intentions(["box", "apple"])]
    assert "put the apple into the box" in texts
    assert texts.index("put the apple into the box") < texts.index("eat the apple")
    # gaze order still comes first where both ways make sense
    both = [c.text for c in candidate_intentions(["bowl", "box"])]
    assert both.index("put the bowl into the box") < both.index("put the box into the bowl")


def test_two_questions_may_start_alike_when_they_are_about_different_objects():
    from mindeye_kit.reasoning.inference import pick_diverse
    from mindeye_kit.types import Intention

    ranked = [Intention("pour water from the bottle into the mug", ("bottle", "mug")),
              Intention("pour water from the bottle into the mug now", ("bottle", "mug")),
              Intention("pour water from the bottle into the cup", ("bottle", "cup")),
              Intention("drink from the mug", ("mug",))]
    texts = [i.text for i in pick_diverse(ranked)]
    assert texts == ["pour water from the bottle into the mug",
                     "pour water from the bottle into the cup", "drink from the mug"]
