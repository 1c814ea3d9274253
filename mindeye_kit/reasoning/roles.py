"""Roles for a label: from the knowledge, else by composition, else (later) from the LLM.

Composition reads a label the knowledge does not list as modifiers + head: "milk carton" is a
carton (a liquid source) holding milk, "glass of water" a glass (drinkware) of water, so a
drink; "kitchen trash can" a trash can. The head is the longest known end of the label (or,
for one closed word such as "houseplant", a known end of at least three letters after a
prefix of three); the knowledge's composition rules then add roles from what the modifier is
("medicine bottle": a container of medicine is a medicine). When even the head is unknown,
a known modifier still tells something ("sugar cubes" are sugar), marked as a weak guess.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from .knowledge import Knowledge, _clean_label

LEADING = ("the ", "a ", "an ", "my ", "some ")


@dataclass(frozen=True)
class RoleAssignment:
    """What a label is taken to be, and why: `source` is "knowledge", "composition", "llm" or
    "none" (nothing known: only the generic candidates apply). Candidates that need a role in
    `guessed` rest on the model's guess alone and come after those the knowledge supports."""

    label: str
    roles: frozenset[str]
    source: str
    why: str
    content: str | None = None  # what it holds ("milk" for a milk carton)
    key: str | None = None  # the knowledge entry whose uses apply (the head for a compound)
    weak: bool = False  # a guess from a modifier alone: the LLM may add to it
    open: bool = False  # a compound whose modifier no rule explains: the LLM may add to it
    llm_scores: tuple[tuple[str, float], ...] = field(default=())
    guessed: frozenset[str] = frozenset()  # roles only the LLM gives (and what they imply)


def _strip(label: str) -> str:
    low = _clean_label(label)
    for lead in LEADING:
        if low.startswith(lead) and len(low) > len(lead):
            low = low[len(lead):]
    return low


def _listed(knowledge: Knowledge, phrase: str):
    key = knowledge.lookup(phrase)
    if key is None:
        return None
    return key, knowledge.expand(knowledge.listed_roles(key) or {"portable"})


def _compose(knowledge: Knowledge, label: str, head_key: str, head_roles: set[str],
             modifier: str | None, how: str) -> RoleAssignment:
    roles = set(head_roles)
    content = knowledge.content_of(head_key)
    notes = [f"head {head_key!r} ({', '.join(sorted(head_roles))})"]
    mod = _listed(knowledge, modifier) if modifier else None
    explained = modifier is None
    if mod is not None:
        mod_key, mod_roles = mod
        gained: list[str] = []
        for rule in knowledge.composition:
            if rule.head in head_roles and rule.modifier in mod_roles:
                gained += [g for g in rule.gives if g not in gained]
        if gained:
            explained = True
            roles |= knowledge.expand(gained)
            content = modifier
            notes.append(f"{modifier!r} is {', '.join(sorted(mod_roles & {r.modifier for r in knowledge.composition}))}"
                         f" -> {', '.join(gained)}")
        elif content is None and head_roles & {"container", "liquid_source", "drinkware"}:
            content = modifier
    return RoleAssignment(label, frozenset(knowledge.expand(roles)), "composition",
                          f"{how}: " + "; ".join(notes), content, head_key,
                          open=not explained)


def assign_roles(knowledge: Knowledge, label: str) -> RoleAssignment:
    """Roles of one label from the knowledge and composition alone (no LLM)."""
    phrase = _strip(label)
    listed = _listed(knowledge, phrase)
    if listed is not None:
        key, roles = listed
        where = ", ".join(knowledge.origin.get(key, ["the knowledge"]))
        content = knowledge.content_of(key)
        if content is None and " " in key:  # "tea bag" holds tea, as composition reads it
            content = _unlisted(knowledge, label, key).content
        return RoleAssignment(label, frozenset(roles), "knowledge", f"listed as {key!r} in "
                              f"{where}", content, key)
    return _unlisted(knowledge, label, phrase)


def _unlisted(knowledge: Knowledge, label: str, phrase: str) -> RoleAssignment:
    if " of " in phrase:  # "glass of water", "box of tissues"
        head, _, rest = phrase.partition(" of ")
        found = _listed(knowledge, _strip(head))
        if found is not None:
            return _compose(knowledge, label, found[0], found[1], _strip(rest),
                            f"'{head} of {rest}'")
    words = phrase.split()
    for k in range(1, len(words)):  # longest known end first
        found = _listed(knowledge, " ".join(words[k:]))
        if found is None:
            continue
        modifiers = words[:k]
        for j in range(len(modifiers)):  # the longest known modifier phrase next to the head
            candidate = " ".join(modifiers[j:])
            if knowledge.lookup(candidate) is not None:
                return _compose(knowledge, label, found[0], found[1], candidate,
                                f"compound '{candidate} + {' '.join(words[k:])}'")
        composed = _compose(knowledge, label, found[0], found[1], None,
                            f"compound '{' '.join(modifiers)} + {' '.join(words[k:])}'")
        return replace(composed, open=True)  # modifiers the knowledge does not know
    if len(words) == 1:  # a closed compound: "houseplant", "teaspoon"
        word = words[0]
        for cut in range(3, len(word) - 2):
            found = _listed(knowledge, word[cut:])
            if found is not None:
                prefix = word[:cut]
                return _compose(knowledge, label, found[0], found[1],
                                prefix if knowledge.lookup(prefix) else None,
                                f"closed compound '{prefix} + {word[cut:]}'")
    for j in range(len(words) - 1):  # head unknown: what a known modifier says
        for i in range(len(words) - 1, j, -1):
            candidate = " ".join(words[j:i])
            found = _listed(knowledge, candidate)
            if found is not None:
                return RoleAssignment(label, frozenset(found[1] | {"portable"}), "composition",
                                      f"head unknown; the modifier {candidate!r} is "
                                      f"{', '.join(sorted(found[1]))}", candidate,
                                      None, weak=True)
    return RoleAssignment(label, frozenset({"portable"}), "none",
                          "not in the knowledge and no known part: generic candidates only")
