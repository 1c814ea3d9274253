"""Candidate intentions from what the objects looked at afford, by their roles.

The knowledge (roles, per-role uses, combinations of two and three roles, generic fetching)
is data: `knowledge.py` loads it from the shipped TOML files and a lab's own. Each label gets
roles from the knowledge, by composition, or from the LLM (`roles.py`, `role_llm.py`); this
module turns roles into intentions, each with the reason it was proposed (`mindeye llm
explain` shows them). Order is preference, and the LLM ranking keeps it as a prior: objects
used together before any one object's uses (three before two), gaze order before other
orders, then one object's own uses, its roles' uses, and generic fetching last. That order
holds within each standing, by the evidence a candidate rests on: the knowledge's (listed or
composed roles) first; then a combination that needs a role only the LLM's guess gave, since
the gaze on both objects bears the guess out (it makes them usable together); then the
generic ones, which fit any object; last a guessed use of one object, which only the guess
supports (the best guess is right 40 % of the time on the knowledge's own labels). A guess
adds candidates; it never pushes the knowledge's own down the order.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Sequence

from ..types import Intention
from .knowledge import Knowledge, default_knowledge
from .roles import RoleAssignment, assign_roles


KNOWLEDGE, GENERIC = "knowledge", "generic"
GUESS_TOGETHER, GUESS_ALONE = "llm guess, objects together", "llm guess, one object"
STANDINGS = (KNOWLEDGE, GUESS_TOGETHER, GENERIC, GUESS_ALONE)  # the evidence, strongest first


@dataclass(frozen=True)
class Proposal:
    intention: Intention
    why: str
    standing: str = KNOWLEDGE


def _content(knowledge: Knowledge, a: RoleAssignment, role: str | None) -> str:
    if a.content:
        return a.content
    spec = knowledge.roles.get(role) if role else None
    if spec is not None and spec.content:
        return spec.content
    for name in knowledge.roles:  # the first role it has that names a default content
        if name in a.roles and knowledge.roles[name].content:
            return knowledge.roles[name].content
    return a.label


def _slots(knowledge: Knowledge, names: str, people: Sequence[RoleAssignment],
           roles: Sequence[str | None]) -> dict[str, str]:
    out: dict[str, str] = {}
    for name, a, role in zip(names, people, roles):
        out[name] = a.label
        out[f"{name}_content"] = _content(knowledge, a, role)
    return out


def _as(a: RoleAssignment, role: str) -> str:
    return f"{a.label} as {role}" + (" (the LLM's guess)" if role in a.guessed else "")


def propose(objects: Sequence[str], knowledge: Knowledge | None = None,
            assignments: Sequence[RoleAssignment] | None = None) -> list[Proposal]:
    """Every intention the knowledge suggests for objects in gaze order (de-duplicated)."""
    knowledge = knowledge or default_knowledge()
    if assignments is None:
        assignments = [assign_roles(knowledge, o) for o in objects]
    found: list[Proposal] = []

    def add(text: str, involved: tuple[str, ...], why: str, standing: str) -> None:
        found.append(Proposal(Intention(text=text, objects=involved), why, standing))

    def resting_on(group: Sequence[RoleAssignment], roles: Sequence[str]) -> str:
        if not any(r in a.guessed for r, a in zip(roles, group)):
            return KNOWLEDGE
        return GUESS_TOGETHER if len(group) > 1 else GUESS_ALONE

    def combine(size: int, orders) -> None:
        for order in orders:
            group = [assignments[i] for i in order]
            for combo in knowledge.combinations:
                if len(combo.roles) != size:
                    continue
                if all(role in a.roles for role, a in zip(combo.roles, group)):
                    slots = _slots(knowledge, "abc", group, combo.roles)
                    add(combo.text.format(**slots), tuple(a.label for a in group),
                        "combination " + " + ".join(
                            _as(a, role) for role, a in zip(combo.roles, group)),
                        resting_on(group, combo.roles))

    n = len(assignments)
    combine(3, itertools.permutations(range(n), 3))
    pairs = [(i, j) for i in range(n) for j in range(i + 1, n)]
    combine(2, pairs + [(j, i) for i, j in pairs])
    for a in assignments:
        if a.key is not None:
            for template in knowledge.uses_of(a.key):
                slots = _slots(knowledge, "o", [a], [None])
                add(template.format(**slots), (a.label,), f"a use of {a.key!r}", KNOWLEDGE)
        for role, spec in knowledge.roles.items():
            if role in a.roles:
                for template in spec.uses:
                    add(template.format(**_slots(knowledge, "o", [a], [role])), (a.label,),
                        _as(a, role), resting_on([a], [role]))
    for a in assignments:
        if "portable" in a.roles:
            for template in knowledge.generic_portable:
                add(template.format(o=a.label, o_content=a.label), (a.label,),
                    f"generic: {a.label} can be carried", GENERIC)
    for i, j in pairs:
        a, b = assignments[i], assignments[j]
        for template in knowledge.generic_pair:
            add(template.format(**_slots(knowledge, "ab", [a, b], [None, None])),
                (a.label, b.label), "generic: any two objects", GENERIC)
    return in_standing_order(found)


def in_standing_order(found: Sequence[Proposal]) -> list[Proposal]:
    """The candidates by `STANDINGS`, each standing in the order found; a text proposed
    twice keeps its strongest standing."""
    out: list[Proposal] = []
    seen: set[str] = set()
    for standing in STANDINGS:
        for p in found:
            if p.standing == standing and p.intention.text.lower() not in seen:
                seen.add(p.intention.text.lower())
                out.append(p)
    return out


def candidate_intentions(objects: Sequence[str], knowledge: Knowledge | None = None,
                         assignments: Sequence[RoleAssignment] | None = None
                         ) -> list[Intention]:
    return [p.intention for p in propose(objects, knowledge, assignments)]


def roles_of(label: str, knowledge: Knowledge | None = None) -> set[str]:
    """A label's roles from the knowledge and composition (no LLM)."""
    return set(assign_roles(knowledge or default_knowledge(), label).roles)
