"""Intention benchmark: top-1 and top-3 of `infer_intentions` over sequences.jsonl.

    .venv/bin/python benchmarks/intentions/run.py                     # embedded default
    .venv/bin/python benchmarks/intentions/run.py --method chat --limit 20
    .venv/bin/python benchmarks/intentions/run.py --method kb-order   # candidates, no LLM
    .venv/bin/python benchmarks/intentions/run.py --llm openai --json
    .venv/bin/python benchmarks/intentions/run.py --data benchmarks/intentions/unseen.jsonl
    .venv/bin/python benchmarks/intentions/run.py --no-llm-roles --shipped core.toml ...
    .venv/bin/python benchmarks/intentions/run.py --score-cache /tmp/scores.json ...

Files: sequences.jsonl and heldout.jsonl, whose labels the first knowledge base lists (but
one, "stapler"); unseen.jsonl, whose labels it did not list when they were written (issue
#17, committed before any knowledge for them). --shipped core.toml keeps only the first
knowledge base's vocabulary (roles, templates and composition rules included), to measure
generalisation to labels no file lists; --no-llm-roles leaves the LLM out of role guessing.
--score-cache keeps the LLM's scores in a file, so that runs comparing rules over the same
candidates score each only once (score_cache.py; their latencies then mean nothing).

Methods: auto (what the session does), chat (the paper's prompt, parsed), fewshot (chat with
two worked examples before the paper's prompt), score (affordance candidates ranked by the LLM),
kb-order (the same candidates in the knowledge base's own order: what the LLM adds), kb-roles
(knowledge order, but labels that knowledge and composition leave open get the LLM's role
guesses: what the LLM's roles add, without its ranking; one scoring call per open label).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections import defaultdict
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from scoring import hit_rank  # noqa: E402

FEWSHOT = [
    ("When the user looks at toothbrush, sink, etc., in sequence, what are the possible intended "
     "actions? Please provide up to three possible intentions.",
     "1. Brush teeth with the toothbrush at the sink\n2. Rinse the toothbrush in the sink\n"
     "3. Put the toothbrush next to the sink"),
    ("When the user looks at lamp, desk, etc., in sequence, what are the possible intended "
     "actions? Please provide up to three possible intentions.",
     "1. Turn on the lamp on the desk\n2. Move the lamp onto the desk\n3. Turn off the lamp"),
]


def load_items(path: Path) -> list[dict]:
    items = []
    for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
        if line.strip():
            try:
                items.append(json.loads(line))
            except json.JSONDecodeError as exc:
                raise SystemExit(f"{path}:{number}: not JSON ({exc.msg})")
    return items


def predict(llm, objects: list[str], method: str, knowledge=None,
            llm_roles: bool = True) -> list[str]:
    from mindeye_kit.errors import NoIntentionFound
    from mindeye_kit.reasoning import infer_intentions
    from mindeye_kit.reasoning.affordances import candidate_intentions
    from mindeye_kit.reasoning.inference import pick_diverse

    if method == "kb-order":
        return [i.text for i in pick_diverse(candidate_intentions(objects, knowledge))]
    if method == "kb-roles":
        from mindeye_kit.reasoning.inference import label_roles

        roles = label_roles(objects, knowledge, llm)
        return [i.text for i in pick_diverse(candidate_intentions(objects, knowledge, roles))]
    if method == "fewshot":
        from mindeye_kit.reasoning import parse_intentions, prompts
        from mindeye_kit.types import ChatMessage

        messages = [prompts.intention_messages(objects)[0]]
        for question, answer in FEWSHOT:
            messages += [ChatMessage("user", question), ChatMessage("assistant", answer)]
        messages.append(prompts.intention_messages(objects)[1])
        reply = llm.chat(messages, max_tokens=80)
        return [i.text for i in parse_intentions(reply.text, objects)]
    try:
        result = infer_intentions(llm, objects, method=method, max_tokens=120,
                                  knowledge=knowledge, llm_roles=llm_roles)
    except NoIntentionFound:
        return []
    return [i.text for i in result.intentions]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--data", type=Path, default=HERE / "sequences.jsonl")
    parser.add_argument("--llm", default="smollm2")
    parser.add_argument("--method", default="auto",
                        choices=["auto", "chat", "fewshot", "score", "kb-order", "kb-roles"])
    parser.add_argument("--limit", type=int, default=0,
                        help="N items spread evenly over the file (for slow chat runs)")
    parser.add_argument("--knowledge", action="append", default=[], metavar="FILE",
                        help="a knowledge file merged over the shipped ones (repeatable)")
    parser.add_argument("--shipped", action="append", metavar="NAME",
                        help="shipped knowledge files to use (default: all); e.g. core.toml")
    parser.add_argument("--no-llm-roles", action="store_true",
                        help="no LLM role guesses for labels knowledge and composition miss")
    parser.add_argument("--score-cache", type=Path, metavar="FILE",
                        help="keep the LLM's scores in FILE and reuse them (rule comparisons)")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    parser.add_argument("--details", type=Path, help="write per-item predictions (JSONL)")
    args = parser.parse_args(argv)

    from tqdm import tqdm

    from mindeye_kit.reasoning.knowledge import SHIPPED, load

    knowledge = load(args.knowledge, shipped=args.shipped or SHIPPED)

    items = load_items(args.data)
    if args.limit and args.limit < len(items):
        items = [items[i * len(items) // args.limit] for i in range(args.limit)]
    llm = None
    if args.method != "kb-order":
        from mindeye_kit.plugins import get_host
        from mindeye_kit.config import load_config

        config = load_config()
        llm = get_host().create("llm", args.llm, config.config.plugin_options(args.llm))
        if args.score_cache:
            from score_cache import RememberedScores

            llm = RememberedScores(llm, args.score_cache)
    per_family: dict[str, list[int | None]] = defaultdict(list)
    rows = []
    started = time.perf_counter()
    for item in tqdm(items, desc=f"{args.llm}/{args.method}", unit="seq", file=sys.stderr):
        t0 = time.perf_counter()
        predicted = predict(llm, item["objects"], args.method, knowledge,
                            not args.no_llm_roles)
        rank = hit_rank(predicted[:3], item["objects"], item["accept"])
        per_family[item["family"]].append(rank)
        rows.append({"id": item["id"], "objects": item["objects"], "predicted": predicted,
                     "rank": rank, "latency_s": round(time.perf_counter() - t0, 3)})
    ranks = [r["rank"] for r in rows]
    if args.score_cache and llm is not None:
        llm.save()
        print(f"{args.score_cache}: {llm.computed} continuations scored in this run",
              file=sys.stderr)

    def share(values, k):
        return round(sum(1 for r in values if r is not None and r <= k) / max(len(values), 1), 3)

    summary = {"llm": args.llm, "method": args.method, "n": len(rows),
               "knowledge": knowledge.sources, "llm_roles": not args.no_llm_roles,
               "top1": share(ranks, 1), "top3": share(ranks, 3),
               "mean_latency_s": round((time.perf_counter() - started) / max(len(rows), 1), 3),
               "families": {f: {"n": len(v), "top1": share(v, 1), "top3": share(v, 3)}
                            for f, v in sorted(per_family.items())}}
    if args.details:
        args.details.write_text("".join(json.dumps(r) + "\n" for r in rows), encoding="utf-8")
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(f"{args.llm}/{args.method}: n={summary['n']} top1={summary['top1']:.1%} "
              f"top3={summary['top3']:.1%} ({summary['mean_latency_s']} s/seq)")
        for family, stats in summary["families"].items():
            print(f"  {family:10s} n={stats['n']:3d} top1={stats['top1']:.1%} "
                  f"top3={stats['top3']:.1%}")
        for row in rows:
            if row["rank"] is None:
                print(f"  miss {row['id']}: {row['objects']} -> {row['predicted']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
