"""Object knowledge as data: the shipped files, a lab's own file, composition, LLM roles."""

import json
from pathlib import Path

import pytest

from mindeye_kit.config import load_config
from mindeye_kit.reasoning import infer_intentions
from mindeye_kit.reasoning.affordances import candidate_intentions, propose
from mindeye_kit.reasoning.knowledge import KnowledgeError, default_knowledge, from_config, load
from mindeye_kit.reasoning.roles import assign_roles
from mindeye_kit.types import LlmReply

BENCH = Path(__file__).resolve().parents[2] / "benchmarks" / "intentions"


class Indifferent:
    """A scoring LLM that likes nothing in particular: the knowledge's order decides."""

    name = "indifferent"

    def __init__(self):
        self.calls = 0

    def chat(self, messages, *, max_tokens=512, temperature=0.0):
        return LlmReply(text="unused")

    def score(self, messages, continuations):
        self.calls += 1
        return [0.0 for _ in continuations]


def texts(objects, knowledge=None):
    return [c.text for c in candidate_intentions(objects, knowledge)]


def test_the_known_benchmark_labels_are_all_in_the_shipped_knowledge():
    knowledge = default_knowledge()
    for line in (BENCH / "sequences.jsonl").read_text().splitlines():
        for label in json.loads(line)["objects"]:
            assert assign_roles(knowledge, label).source == "knowledge", label


def test_a_lab_file_in_the_config_teaches_a_new_object_without_code(tmp_path):
    (tmp_path / "lab_objects.toml").write_text('''
[roles.feeder]
about = "a spoon the robot feeds the user with"
statement = "It is a spoon for feeding someone."
implies = ["portable"]

[lists]
feeder = ["zorbel spoon"]
liquid_source = ["glubwump"]

[objects.glubwump]
content = "broth"

[[combinations]]
roles = ["feeder", "food"]
text = "feed me the {b} with the {a}"
''')
    (tmp_path / "mindeye.toml").write_text('[reasoning]\nknowledge = ["lab_objects.toml"]\n')
    knowledge = from_config(load_config(tmp_path / "mindeye.toml"))
    assert str(tmp_path / "lab_objects.toml") in knowledge.sources
    fed = infer_intentions(Indifferent(), ["zorbel spoon", "soup"], knowledge=knowledge)
    assert fed.intentions[0].text == "feed me the soup with the zorbel spoon"
    poured = infer_intentions(Indifferent(), ["glubwump", "mug"], knowledge=knowledge)
    assert "pour broth from the glubwump into the mug" in [i.text for i in poured.intentions]
    # without the lab file neither object is known
    assert "feed me the soup with the zorbel spoon" not in texts(["zorbel spoon", "soup"])
    assert assign_roles(default_knowledge(), "glubwump").source == "none"


@pytest.mark.parametrize("body, where, what", [
    ('[objects.gizmo]\nroles = ["utensl"]\n', ":2: objects.gizmo.roles", "unknown role 'utensl'"),
    ('[objects.gizmo]\ncolour = "red"\n', ":2: objects.gizmo.colour", "Extra inputs"),
    ('[[combinations]]\nroles = ["food", "cutter"]\ntext = "cut the {x}"\n',
     ":3: combinations[0].text", "uses {x}"),
    ('[lists]\nfood = "apple"\n', ":2: lists.food", "valid list"),
    ('[objects.gizmo\n', "lab.toml: invalid TOML", "line 1"),
])
def test_a_bad_lab_file_names_file_line_and_key(tmp_path, body, where, what):
    path = tmp_path / "lab.toml"
    path.write_text(body)
    with pytest.raises(KnowledgeError) as caught:
        load([path])
    message = str(caught.value)
    assert str(path) in message and where in message and what in message, message
    assert "Traceback" not in message


def test_a_missing_lab_file_is_a_clear_error(tmp_path):
    with pytest.raises(KnowledgeError, match="knowledge file not found"):
        load([tmp_path / "nope.toml"])


def test_composition_reads_head_and_modifiers():
    k = default_knowledge()
    carton = assign_roles(k, "oat milk carton")
    assert carton.source == "composition" and "liquid_source" in carton.roles
    assert carton.content == "milk"
    glass = assign_roles(k, "glass of lemonade")
    assert {"drink", "drinkware"} <= glass.roles and glass.content == "lemonade"
    jar = assign_roles(k, "aspirin jar")
    assert "medicine" in jar.roles
    bin_ = assign_roles(k, "kitchen trash can")
    assert "waste" in bin_.roles and bin_.key == "trash can"
    closed = assign_roles(k, "deskplant")
    assert "plant" in closed.roles and closed.source == "composition"
    assert assign_roles(k, "zorblat").source == "none"


def test_two_and_three_object_intentions_from_roles():
    assert texts(["oat milk carton", "cup"])[0] == \
        "pour milk from the oat milk carton into the cup"
    tea = texts(["tea bag", "cup", "kettle"])[0]
    assert tea.startswith("make tea") and all(o in tea for o in ("tea bag", "cup", "kettle"))
    assert texts(["aspirin jar", "glass of water"])[0].startswith("take the")
    assert texts(["espresso maker", "mug"])[0].startswith("make ")
    assert texts(["soup spoon", "porridge"])[0] == "eat the porridge with the soup spoon"
    assert texts(["fork", "pasta", "plate"])[0] == "eat the pasta from the plate with the fork"
    stir = texts(["sugar bowl", "teaspoon", "mug"])[0]
    assert stir.startswith("stir sugar")
    # every candidate says why it was proposed
    assert all(p.why for p in propose(["tea bag", "cup", "kettle"]))


class BiasedRoleModel(Indifferent):
    """Likes the switch statement whatever the object (a bias calibration must remove), and
    the food statement a little more for 'zorblat' than for a content-free label."""

    def score(self, messages, continuations):
        self.calls += 1
        asked = messages[-1].content
        out = []
        for c in continuations:
            value = -3.0
            if "switch" in c:
                value = -1.0
            if "food you eat" in c and "zorblat" in asked:
                value = -2.0
            out.append(value)
        return out


def test_llm_roles_are_calibrated_against_content_free_labels():
    from mindeye_kit.reasoning.role_llm import RoleGuesser

    guesser = RoleGuesser(BiasedRoleModel(), default_knowledge())
    assert guesser.guess("zorblat")[0][0] == "food"  # not the biased "switch"
    llm = BiasedRoleModel()
    result = infer_intentions(llm, ["zorblat"])
    roles = result.roles[0]
    assert roles.source == "llm" and "food" in roles.roles
    assert "eat the zorblat" in [c.text for c in result.candidates]
    without = infer_intentions(BiasedRoleModel(), ["zorblat"], llm_roles=False)
    assert "eat the zorblat" not in [c.text for c in without.candidates]
    assert without.roles[0].source == "none"


class RoleStatements(Indifferent):
    """Scores the role statements for one label as given (content-free labels get -3 for
    each, so a given score is its calibrated lift over -3); every intention alike."""

    def __init__(self, label, liked):
        super().__init__()
        self.label, self.liked = label, liked

    def score(self, messages, continuations):
        self.calls += 1
        asked = messages[-1].content
        if not asked.startswith("What is") or self.label not in asked:
            return [-3.0 for _ in continuations]
        return [next((v for part, v in self.liked.items() if part in c), -3.0)
                for c in continuations]


POURS = "a liquid that you pour out of it"  # liquid_source's statement
DRINKS = "a cup or glass you drink from"  # drinkware's


def test_a_role_only_the_llm_gives_adds_candidates_after_the_knowledge_ones():
    objects = ["zorblat mug", "cup"]  # a known head, a modifier nothing explains
    alone = infer_intentions(Indifferent(), objects, llm_roles=False)
    told = infer_intentions(RoleStatements("zorblat mug", {POURS: -1.0}), objects)
    assert "liquid_source" in told.roles[0].guessed and told.roles[0].source == "llm"
    texts = [c.text for c in told.candidates]
    pour, pour_out = ("pour water from the zorblat mug into the cup",
                      "pour water from the zorblat mug")
    assert {pour, pour_out} <= set(texts) and pour not in [c.text for c in alone.candidates]

    def backed(result):
        return [p.intention.text for p in result.proposals if p.standing == "knowledge"]

    # the knowledge's own candidates come first, in the same order with the guess or without
    assert backed(alone) and texts[:len(backed(told))] == backed(told) == backed(alone)
    # the pair the guess makes usable together before the generic ones, its lone use after
    generic = [texts.index(p.intention.text) for p in told.proposals if p.standing == "generic"]
    assert texts.index(pour) < min(generic) and texts.index(pour_out) > max(generic)


@pytest.mark.parametrize("objects", [["zorblat mug", "cup"], ["zorblat", "cup"]])
def test_a_model_that_tells_no_role_apart_adds_none(objects):
    useless = infer_intentions(Indifferent(), objects)
    alone = infer_intentions(Indifferent(), objects, llm_roles=False)
    assert useless.roles[0].guessed == frozenset()
    assert useless.roles[0].source == alone.roles[0].source != "llm"
    assert [c.text for c in useless.candidates] == [c.text for c in alone.candidates]


def test_a_guess_must_beat_the_role_the_knowledge_already_gives():
    # pouring from the zorblat mug is likely, but drinking from it more so: nothing is added
    llm = RoleStatements("zorblat mug", {POURS: -1.5, DRINKS: -1.0})
    roles = infer_intentions(llm, ["zorblat mug", "cup"]).roles[0]
    assert roles.guessed == frozenset() and "liquid_source" not in roles.roles
