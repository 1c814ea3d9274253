"""A scoring LLM whose scores are kept in a file, so runs that compare rules share them.

The local model's `score` gives each continuation what it would get alone (docs/llm.md, "The
local model": one prompt, any other continuations beside it), so a score depends only on the
messages and that continuation, to about 1e-5. Runs of the intention benchmark that differ in
a rule (the LLM's role guesses or not, another order of the same candidates) then compute only
the continuations no earlier run scored. The answers are the model's; the latencies of a run
that used the file say nothing.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path


class RememberedScores:
    """`score` and `chat` of `llm`, with every score kept in `path` (JSON) across runs."""

    def __init__(self, llm, path: Path):
        self.llm = llm
        self.name = getattr(llm, "name", type(llm).__name__)
        self.path = Path(path)
        held = (json.loads(self.path.read_text(encoding="utf-8")) if self.path.exists()
                else {"llm": self.name, "scores": {}})
        if held.get("llm") != self.name:
            raise SystemExit(f"{self.path}: scores of the LLM {held.get('llm')!r}, not "
                             f"{self.name!r}; give another --score-cache file")
        self.memo: dict[str, float] = held["scores"]
        self.computed = 0  # continuations this run had to score
        self._saved = time.monotonic()

    def chat(self, messages, **options):
        return self.llm.chat(messages, **options)

    @staticmethod
    def _key(messages, continuation: str) -> str:
        return json.dumps([[m.role, m.content] for m in messages] + [continuation])

    def score(self, messages, continuations):
        keys = [self._key(messages, c) for c in continuations]
        missing = list(dict.fromkeys(c for c, k in zip(continuations, keys)
                                     if k not in self.memo))
        if missing:
            for text, value in zip(missing, self.llm.score(messages, missing)):
                self.memo[self._key(messages, text)] = value
            self.computed += len(missing)
            if time.monotonic() - self._saved > 30:  # an interrupted run keeps most of its work
                self.save()
        return [self.memo[k] for k in keys]

    def save(self) -> None:
        tmp = self.path.with_name(self.path.name + ".tmp")
        tmp.write_text(json.dumps({"llm": self.name, "scores": self.memo}), encoding="utf-8")
        os.replace(tmp, self.path)
        self._saved = time.monotonic()
