"""Roles for a label the knowledge cannot place, from a scoring LLM's likelihoods.

The model hears "What is a thermos? Answer in one short sentence." and each role's statement
("It holds a liquid that you pour out of it.") is scored as the answer. A small model likes
some statements whatever the object (its bias), so each score is calibrated against the same
question about content-free labels ("N/A", "thing"), as the plan chooser calibrates against
"do something" and as Zhao et al. (2021, "Calibrate before use") do for few-shot prompts.
The roles whose calibrated score is best, within `MARGIN` of the best, are taken (at most
`MAX_ROLES`), under two contrasts: a role counts only when the model scores it above every
role left out (a model that likes all statements alike singles out none), and above the roles
the label is already known to have ("clean mug": the liquid-source statement must beat the
mug's own "a cup or glass you drink from"). The model then adds what it prefers to the
knowledge, never what it merely also finds likely. Results are remembered per label, so each
label costs one scoring call.
"""

from __future__ import annotations

import threading
from dataclasses import replace

from ..types import ChatMessage
from .knowledge import Knowledge
from .roles import RoleAssignment

CONTENT_FREE = ("N/A", "thing")
# Chosen on the labels the shipped knowledge lists (its own answers), never on the intention
# benchmark (benchmarks/intentions/role_guesses.py; docs/results.md): on 40 of
# core.toml's labels the calibrated best role is right 40 % of the time (raw: 27.5 %), one of
# the best two 67.5 %, so the best two are taken unless the second is far behind.
MARGIN = 1.0
MAX_ROLES = 2
SYSTEM = "You say in one short sentence what an everyday object is and what it is for."


def question(label: str) -> list[ChatMessage]:
    article = "an" if label[:1].lower() in "aeiou" else "a"
    return [ChatMessage("system", SYSTEM),
            ChatMessage("user", f"What is {article} {label}? Answer in one short sentence.")]


class RoleGuesser:
    """Calibrated role statements for one scoring LLM and one knowledge (thread-safe cache)."""

    def __init__(self, llm, knowledge: Knowledge, margin: float = MARGIN,
                 max_roles: int = MAX_ROLES):
        self.llm = llm
        self.knowledge = knowledge
        self.margin = margin
        self.max_roles = max_roles
        self.roles = [name for name, spec in knowledge.roles.items() if spec.statement]
        self.statements = [knowledge.roles[name].statement for name in self.roles]
        self._baseline: list[float] | None = None
        self._memo: dict[str, list[tuple[str, float]]] = {}
        self._lock = threading.Lock()

    def baseline(self) -> list[float]:
        if self._baseline is None:
            rows = [self.llm.score(question(free), self.statements) for free in CONTENT_FREE]
            self._baseline = [sum(col) / len(col) for col in zip(*rows)]
        return self._baseline

    def ranked(self, label: str) -> list[tuple[str, float]]:
        """Every role with its calibrated score, best first."""
        key = label.lower()
        with self._lock:
            if key not in self._memo:
                base = self.baseline()
                scores = self.llm.score(question(label), self.statements)
                calibrated = [s - b for s, b in zip(scores, base)]
                self._memo[key] = sorted(zip(self.roles, calibrated), key=lambda p: -p[1])
            return self._memo[key]

    def guess(self, label: str, known: frozenset[str] = frozenset()) -> list[tuple[str, float]]:
        """The roles the model singles out for `label`, beyond the `known` ones: the best (at
        most `max_roles`, within `margin` of the best) that score above every role left out
        and above every known role that has a statement."""
        ranked = self.ranked(label)
        top = [(r, s) for r, s in ranked[: self.max_roles] if s >= ranked[0][1] - self.margin]
        while top and len(top) < len(ranked) and top[-1][1] <= ranked[len(top)][1]:
            top.pop()  # tied with a role left out: the model does not tell them apart
        bar = max((s for r, s in ranked if r in known), default=float("-inf"))
        return [(r, s) for r, s in top if r not in known and s > bar]

    def refine(self, assignment: RoleAssignment) -> RoleAssignment:
        """Add the LLM's roles to an assignment that knowledge and composition left open: no
        entry at all, only a modifier's guess ("sugar cubes"), or a known head with a modifier
        no rule explains ("medicine bottle" where medicine is only portable). A listed label,
        or a compound composition fully explains, is returned as it is. The roles only the
        guess gives are marked (`guessed`): candidates that need them come after the ones the
        knowledge supports (`affordances.propose`)."""
        if assignment.source != "none" and not assignment.weak and not assignment.open:
            return assignment
        known = frozenset(r for r in assignment.roles if r in self.roles)
        guessed = self.guess(assignment.label, known)
        before = assignment.why + "; " if assignment.source != "none" else ""
        if not guessed:
            best = self.ranked(assignment.label)[0]
            return replace(assignment, why=before + "the LLM's calibrated role statements "
                           f"single out no other role (best: {best[0]} {best[1]:+.2f})")
        added = self.knowledge.expand([r for r, _ in guessed]) | {"portable"}
        said = ", ".join(f"{r} ({s:+.2f})" for r, s in guessed)
        return replace(assignment, roles=frozenset(added | assignment.roles), source="llm",
                       why=before + f"the LLM's calibrated role statements: {said}",
                       llm_scores=tuple(guessed), guessed=frozenset(added - assignment.roles))
