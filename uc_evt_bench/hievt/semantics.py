"""Stage 1, semantic parsing: the target category and its attributes (paper, eq. C_t = P_sem(I_t))."""

from __future__ import annotations

from dataclasses import dataclass

from uc_evt_bench.hievt.text import words

# Surface word -> category. Everyone human is a "person": the benchmark's
# segmentation prompt and the paper's real-world runs both use "person".
CATEGORY_WORDS: dict[str, str] = {
    **dict.fromkeys(
        "person persons people man men woman women guy guys lady ladies gentleman gentlemen pedestrian pedestrians "
        "human humans boy boys girl girls kid kids child children runner jogger walker hiker player individual "
        "someone somebody adult teenager teen worker officer passerby stranger fellow dude".split(),
        "person",
    ),
    **dict.fromkeys("car cars auto automobile sedan suv taxi".split(), "car"),
    **dict.fromkeys("truck trucks lorry".split(), "truck"),
    **dict.fromkeys("vehicle vehicles van".split(), "vehicle"),
    **dict.fromkeys("bus buses".split(), "bus"),
    **dict.fromkeys("bicycle bicycles bike bikes cyclist".split(), "bicycle"),
    **dict.fromkeys("motorcycle motorcycles motorbike motorbikes scooter".split(), "motorcycle"),
    **dict.fromkeys("dog dogs puppy".split(), "dog"),
    **dict.fromkeys("cat cats kitten".split(), "cat"),
    **dict.fromkeys("horse horses".split(), "horse"),
    **dict.fromkeys("robot robots".split(), "robot"),
    **dict.fromkeys("drone drones".split(), "drone"),
    **dict.fromkeys("animal animals".split(), "animal"),
    **dict.fromkeys("ball".split(), "ball"),
}
_GREY = {"gray": "grey"}
COLOURS = frozenset(
    "red blue green yellow orange purple violet pink brown black white grey gray beige maroon navy "
    "cyan magenta teal turquoise gold golden silver khaki olive crimson".split()
)
# Adjectives that describe the target only when they stand before its noun
# ("the tall man"), since "short" or "little" also describe distances.
DESCRIPTORS = frozenset(
    "tall short small big large little old young elderly bald blond blonde fat thin slim skinny heavy "
    "bearded muscular injured running walking jogging limping masked hooded".split()
)


@dataclass(frozen=True)
class Target:
    """The target an instruction names."""

    category: str | None  # None when the instruction names none ("move closer")
    attributes: tuple[str, ...]


def parse_target(text: str) -> Target:
    """Category and attributes named in ``text``: colours anywhere, descriptors before the noun.

    >>> parse_target("Get closer to the blue car")
    Target(category='car', attributes=('blue',))
    """
    tokens = words(text)
    category = None
    noun_at = None
    for i, tok in enumerate(tokens):
        if tok in CATEGORY_WORDS:
            category, noun_at = CATEGORY_WORDS[tok], i
            break
    attrs: list[str] = []
    if noun_at is not None:
        j = noun_at - 1
        while j >= 0 and (tokens[j] in DESCRIPTORS or tokens[j] in COLOURS):
            j -= 1
        attrs.extend(t for t in tokens[j + 1 : noun_at] if t in DESCRIPTORS)
    for tok in tokens:
        if tok in COLOURS:
            attrs.append(_GREY.get(tok, tok))
    seen: dict[str, None] = {}
    for a in attrs:
        seen.setdefault(a, None)
    return Target(category, tuple(seen))
