"""The intention benchmark's scoring: only words beyond the object names earn credit."""

import importlib.util
import json
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[2] / "benchmarks" / "intentions"


@pytest.fixture(scope="module")
def scoring():
    spec = importlib.util.spec_from_file_location("intent_bench_scoring", BENCH / "scoring.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_object_words_earn_nothing(scoring):
    objects, accept = ["watering can", "plant"], ["water"]
    assert not scoring.acceptable("use the watering can", objects, accept)
    assert scoring.acceptable("water the plant", objects, accept)
    assert scoring.acceptable("watering the plants", ["plant"], accept)
    assert not scoring.acceptable("the plants", ["plant"], accept)


def test_multi_word_answers_need_every_word(scoring):
    assert scoring.acceptable("turn on the lamp", ["lamp"], ["turn on"])
    assert not scoring.acceptable("turn the lamp", ["lamp"], ["turn on"])
    assert scoring.hit_rank(["eat it", "read the book"], ["book"], ["read"]) == 2
    assert scoring.hit_rank(["eat it"], ["book"], ["read"]) is None


def test_the_benchmark_files_are_well_formed():
    families = set()
    total = 0
    for name in ("sequences.jsonl", "heldout.jsonl"):
        for line in (BENCH / name).read_text().splitlines():
            item = json.loads(line)
            assert item["objects"] and item["accept"] and item["id"]
            families.add(item["family"])
            total += 1
    assert total >= 60
    assert {"fetch", "put_into", "water", "toggle", "pour", "everyday"} <= families


def test_the_unseen_part_is_well_formed_and_large_enough():
    # labels outside the knowledge as it stood when they were written (issue #17)
    items = [json.loads(line) for line in (BENCH / "unseen.jsonl").read_text().splitlines()]
    assert len(items) >= 60
    assert len({i["id"] for i in items}) == len(items)
    for item in items:
        assert item["objects"] and item["accept"] and item["family"]
        assert all(isinstance(o, str) and o == o.strip().lower() for o in item["objects"])


def test_a_score_cache_scores_each_continuation_once_and_keeps_to_its_model(tmp_path):
    from mindeye_kit.reasoning import infer_intentions

    spec = importlib.util.spec_from_file_location("intent_bench_cache", BENCH / "score_cache.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)

    class Counting:
        name = "counting"

        def __init__(self):
            self.scored = []

        def chat(self, messages, **options):
            raise AssertionError("not asked to chat")

        def score(self, messages, continuations):
            self.scored += continuations
            return [-float(len(c)) / 10 for c in continuations]  # shorter is likelier

    path = tmp_path / "scores.json"
    first = module.RememberedScores(Counting(), path)
    fresh = infer_intentions(first, ["kettle", "cup"])
    first.save()
    again = module.RememberedScores(Counting(), path)
    assert infer_intentions(again, ["kettle", "cup"]).intentions == fresh.intentions
    assert first.computed > 0 and again.computed == 0 and again.llm.scored == []
    other = Counting()
    other.name = "another model"
    with pytest.raises(SystemExit, match="counting"):
        module.RememberedScores(other, path)
