"""Stage 2a, the embedded parser of spatial meaning: words -> how rho and theta should change.

Reads distance words (close, far, 3 meters), comparatives (closer, a greater
distance, back off), direction words (left, left of center, along the right
side), negation and complaints (not so close, too far to the left), keep
phrases (the same direction) and degree words (a bit, much). Each clause is
read on its own and later clauses win, so "move left, no, right" goes right.

Convention: left/right always name where the *target* should appear in the
view (Table 4: "shift a bit to the left" is -20 deg), whoever moves.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from uc_evt_bench.hievt.goal import Component, GoalRange, SpatialMeaning
from uc_evt_bench.hievt.text import clauses

STATE_VERBS = frozenset(
    "keep keeps keeping kept maintain maintains maintaining maintained ensure ensures ensuring make sure "
    "stay stays staying stayed remain remains remaining hold holds holding position positioned positioning "
    "place placed put have leave frame framed align aligned park set sit sits is are be being".split()
)
MOTION_VERBS = frozenset(
    "move moves moving moved shift shifts shifting shifted go goes going get gets getting come comes coming "
    "bring brings bringing step steps slide slides drift drifts nudge edge push pull head swing veer walk "
    "drive roll scoot slip turn pan rotate swivel steer adjust reposition travel let".split()
)
_NUMBER_WORDS = {"a": 1, "an": 1, "one": 1, "two": 2, "three": 3, "four": 4, "five": 5, "six": 6, "half a": 0.5}
_UNIT_CM = {"meter": 100, "meters": 100, "m": 100, "cm": 1, "feet": 30.48, "foot": 30.48, "ft": 30.48,
            "step": 75, "steps": 75, "pace": 75, "paces": 75, "yard": 91.44, "yards": 91.44}
_NUM = r"(\d+(?:\.\d+)?|half a|an|a|one|two|three|four|five|six)"
# A word starts the quantity and a number word stands apart from its unit: "am", "team" and "someone steps" hold
# no "a m" or "one step"; "3m" and "3 m" are quantities
_QTY_CM = re.compile(r"\b" + _NUM + r"(?:(?<=\d) ?| )(meters?|m|cm|feet|foot|ft|steps?|paces?|yards?)\b")
_PLACE_AFTER_QTY = re.compile(r" (?:away|behind|apart|off)\b")
_QTY_DEG = re.compile(r"(\d+(?:\.\d+)?) ?(?:degrees?|deg)\b")
_HEDGE = re.compile(r"\b(a (?:little |tiny |wee )?bit|a little|a tiny|slightly|somewhat|a tad|a touch|a smidge|"
                    r"marginally|a hair|a notch|gently|lightly|just a little)\b")
_BOOST = re.compile(r"\b(much|a lot|lots|way|significantly|considerably|substantially|a great deal|far more)\b")
_NEGATION = frozenset({"not", "never", "no", "stop", "avoid"})
_SIDE_NOUN = r"(?: hand)?(?: (?:side|edge|part|half|third|portion|corner|area|region|flank|border))"
_ART = r"(?:the |your |his |her |its |their |my )?"
_DIR_NOUN_BLOCK = re.compile(r"^ (?:now|away|there|here|behind|next|in|at|on|by|beside|after|before|ahead|under|"
                             r"above|back|distance|amount|spot|way|size|position|place)\b")


@dataclass(frozen=True)
class _Cue:
    component: str  # "rho" | "theta"
    mode: str  # "absolute" | "relative" | "keep" | "decide" (theta: the clause's verbs decide)
    sign: float  # direction (+1 further / right, -1 closer / left) or absolute symbol
    at: int  # character position in the clause
    score: int = 0  # for "decide": > 0 relative, <= 0 absolute
    final: bool = False  # the rule already read a negation ("not so close"): no second one


# (pattern, component, mode, sign). Order matters: earlier rules consume text.
# Signs: rho relative -1 closer / +1 further; rho absolute -1 close / +1 far;
# theta -1 left / +1 right / 0 center.
_THETA_RULES = [
    (r"\btoo (?:far |much )?(?:to |toward |over to |on )?" + _ART + r"(left|right)\b", "relative", "opposite"),
    (r"\bnot (?:so |that |as )?far (?:to |toward )?" + _ART + r"(left|right)\b", "relative", "opposite"),
    (r"\b(?:more|further|even more|farther|a bit more|a little more) (?:to |toward |over to |into )?" + _ART
     + r"(left|right)\b", "relative", "same"),
    (r"\balong " + _ART + r"(left|right)" + _SIDE_NOUN + r"?\b", "relative", "same"),
    (r"\b(left|right)ward\b", "relative", "same"),
    (r"\b(?:(?:to|on|at) " + _ART + r")?(left|right)" + _SIDE_NOUN + r"? of " + _ART
     + r"(?:center|middle|frame|view|screen|image|picture)\b",
     "absolute", "same"),
    (r"\b(?:on|at|in|onto|into|over on) " + _ART + r"(?:far |extreme )?(left|right)" + _SIDE_NOUN + r"?\b",
     "absolute", "same"),
    (r"\b(?:to|toward|over to) " + _ART + r"(?:far |extreme )?(left|right)" + _SIDE_NOUN + r"\b", "decide+1", "same"),
    (r"\b(?:far |extreme )?(left|right)" + _SIDE_NOUN + r"\b", "absolute", "same"),
    (r"\b(?:dead |right |directly |exactly |squarely )?(?:in |at |to |into )?(?:the )?(?:dead )?"
     r"(?:center|middle|centered|central|centrally)\b", "absolute", "center"),
    (r"\b(?:straight|dead|directly) ahead\b|\bin (?:the )?crosshairs\b", "absolute", "center"),
    (r"\b(?:to |toward |over to |on |at |in )?" + _ART + r"(?:far )?(left|right)\b", "decide", "same"),
]
_RHO_RULES = [
    (r"\bnot (?:so |too |that |as |this |overly |very )?(?:close|near|nearby)\b", "relative", +1),
    (r"\bnot (?:so |too |that |as |this |overly |very )?far(?: away| off)?\b", "relative", -1),
    (r"\b(?:too|overly|way too|much too|so) (?:close|near)\b|\bless (?:close|near)\b", "relative", +1),
    (r"\b(?:too|overly|way too|much too) far(?: away| off)?\b|\bless far\b", "relative", -1),
    (r"\b(?:far|distant)(?: away)? from (?:you|me|us|yourself|the camera|the tracker|the robot|the drone|the agent)\b",
     "relative", +1),
    (r"\b(?:close|near)(?: up)? to (?:you|me|us|yourself|the camera|the tracker|the robot|the drone|the agent)\b",
     "relative", -1),
    (r"\b(?:same|current|present|existing|constant|steady|fixed|similar|this|that) "
     r"(?:distance|range|gap|spacing|separation)\b", "keep", 0),
    (r"\b(?:closer|nearer)\b|\bclose (?:the|that|this) (?:gap|distance)\b", "relative", -1),
    (r"\b(?:reduce|decrease|shorten|cut|narrow|shrink|lessen|minimi[sz]e|tighten|lower)(?: \w+){0,3}? "
     r"(?:distance|gap|space|separation|spacing|range)\b", "relative", -1),
    (r"\b(?:less|smaller|shorter|reduced) (?:distance|gap|space|separation|spacing)\b", "relative", -1),
    (r"\b(?:approach|approaching|come in|move in|draw near|catch up|move forward|go forward|come forward|"
     r"step forward|drive forward|advance|step up|zoom in|get in close|close in)\b", "relative", -1),
    (r"\b(?:bigger|larger) (?:in|on) " + _ART + r"(?:frame|image|view|screen|picture|shot)\b|"
     r"\b(?:appear|appears|look|looks|make \w+) (?:bigger|larger)\b", "relative", -1),
    (r"\bfurther\b", "relative", +1),
    (r"\b(?:increase|widen|extend|lengthen|expand|grow|add|enlarge|raise|double|maximi[sz]e)(?: \w+){0,3}? "
     r"(?:distance|gap|space|separation|spacing|room|range)\b", "relative", +1),
    (r"\b(?:more|greater|larger|bigger|longer|extra|additional|increased) "
     r"(?:distance|gap|space|separation|spacing|room|range)\b", "relative", +1),
    (r"\b(?:back off|back up|back away|step back|move back|fall back|drop back|hang back|pull back|stay back|"
     r"go back|get back|keep back|retreat|recede|zoom out|ease off|ease back|lag behind|trail behind)\b",
     "relative", +1),
    (r"\bgive(?: \w+){0,2}? (?:space|room|distance)\b|\bkeep (?:your|a|some|more) (?:distance|space)\b",
     "relative", +1),
    (r"\bsmaller (?:in|on) " + _ART + r"(?:frame|image|view|screen|picture|shot)\b|"
     r"\b(?:appear|appears|look|looks|make \w+) smaller\b", "relative", +1),
    (r"\b(?:as close as (?:possible|you can)|closest|nearest|up close|close up|close by|close range|short range|"
     r"short distance|nearby|closely|close|near)\b", "absolute", -1),
    (r"\b(?:as far as (?:possible|you can)|furthest|far away|far off|far distance|long distance|long range|"
     r"in the distance|at a distance|a long way|distant|far)\b", "absolute", +1),
    (r"\baway\b", "relative", +1),
]
_THETA_COMPILED = [(re.compile(p), m, s) for p, m, s in _THETA_RULES]
_RHO_COMPILED = [(re.compile(p), m, s) for p, m, s in _RHO_RULES]
_BOTH_KEEP = re.compile(r"\b(?:same|current|present) (?:position|place|spot)\b|\bwhere (?:he|she|they|it) is\b")
_THETA_KEEP = re.compile(r"\b(?:same|current|present|existing|constant|steady|fixed|this|that|similar) "
                         r"(?:direction|angle|bearing|heading|side|orientation)\b")


def parse_spatial(text: str, goal_range: GoalRange = GoalRange()) -> SpatialMeaning:
    """The spatial meaning of ``text``; empty when it has no distance or direction directive."""
    rho: Component | None = None
    theta: Component | None = None
    verb_class = 0  # inherited by verbless clauses: +1 motion, -2 state, 0 none
    for clause in clauses(text):
        verb_class = _verb_class(clause, verb_class)
        hedge = 0.6 if _HEDGE.search(clause) else 1.5 if _BOOST.search(clause) else 1.0
        cues, dist_cm, deg = _cues(clause, verb_class, hedge)
        for cue in cues:
            comp = _component(cue, clause, goal_range, hedge, dist_cm, deg)
            if comp is None:
                continue
            if cue.component == "rho":
                rho = comp
            else:
                theta = comp
        if dist_cm is not None and not any(c.component == "rho" for c in cues):
            rho = Component("absolute", dist_cm)  # "stay 3 meters away"
    return SpatialMeaning(rho, theta)


def _verb_class(clause: str, inherited: int) -> int:
    tokens = clause.split()
    for i, tok in enumerate(tokens):
        if tok in STATE_VERBS:
            return -2
        if tok in MOTION_VERBS:
            return +1
    return inherited


def _cues(clause: str, verb_class: int, hedge: float) -> tuple[list[_Cue], float | None, float | None]:
    """Cues found in ``clause`` in reading order, plus an explicit distance [cm] and angle [deg]."""
    text = clause
    dist_cm = deg = None
    m = _QTY_CM.search(text)
    if m:
        dist_cm = float(_NUMBER_WORDS.get(m.group(1), m.group(1))) * _UNIT_CM[m.group(2)]
        place = _PLACE_AFTER_QTY.match(text, m.end())
        if place:  # "3 meters away" is a place, not a move away
            text = _blank(text, place.start(), place.end())
    m = _QTY_DEG.search(text)
    if m:
        deg = float(m.group(1))
        text = _blank(text, m.start(), m.end())
    cues: list[_Cue] = []
    for pattern in (_BOTH_KEEP, _THETA_KEEP):
        for m in pattern.finditer(text):
            cues.append(_Cue("theta", "keep", 0.0, m.start()))
            if pattern is _BOTH_KEEP:
                cues.append(_Cue("rho", "keep", 0.0, m.start()))
            text = _blank(text, m.start(), m.end())
    for pattern, mode, sign in _THETA_COMPILED:
        for m in pattern.finditer(text):
            if mode == "decide" and not _is_direction(text, m):
                continue
            side = 0.0 if sign == "center" else (-1.0 if m.group(1) == "left" else 1.0)
            if sign == "opposite":
                side = -side
            score = 0
            if mode.startswith("decide"):
                score = _relative_score(text, m, verb_class, hedge) - (1 if mode == "decide+1" else 0)
                mode = "decide"
            cues.append(_Cue("theta", mode, side, m.start(), score, _is_final(m)))
            text = _blank(text, m.start(), m.end())
    for pattern, mode, sign in _RHO_COMPILED:
        for m in pattern.finditer(text):
            cues.append(_Cue("rho", mode, float(sign), m.start(), final=_is_final(m)))
            text = _blank(text, m.start(), m.end())
    cues = [_negate(c) if not c.final and _negated(clause, c.at) else c for c in cues]
    cues = [c for c in cues if c is not None]  # a negated keep or centre says nothing (before the sort reads .at)
    cues.sort(key=lambda c: c.at)
    return cues, dist_cm, deg


def _component(cue: _Cue, clause: str, gr: GoalRange, hedge: float, dist_cm, deg) -> Component | None:
    if cue.mode == "keep":
        return Component("keep")
    if cue.component == "rho":
        if cue.mode == "absolute":
            return Component("absolute", gr.close_cm if cue.sign < 0 else gr.far_cm)
        size = dist_cm if dist_cm is not None else gr.step_cm * hedge
        return Component("relative", cue.sign * size)
    relative = cue.mode == "relative" or (cue.mode == "decide" and cue.score > 0)
    if relative:
        return Component("relative", cue.sign * (deg if deg is not None else gr.step_deg * hedge))
    return Component("absolute", cue.sign * (deg if deg is not None else gr.side_deg))


def _relative_score(text: str, m: re.Match, verb_class: int, hedge: float) -> int:
    """> 0 when a bare direction is a move ("shift to the left"), <= 0 when a place ("keep to the left")."""
    score = verb_class
    if hedge != 1.0:
        score += 1
    if "toward" in m.group(0):
        score += 1
    if re.match(r"\b(?:on|at|in) ", m.group(0)):
        score -= 1
    return score


def _is_direction(text: str, m: re.Match) -> bool:
    """Tells "right" the side from "right now", "right behind" and "left" the verb ("no time left")."""
    word = m.group(1)
    before = text[: m.start(1)].split()
    if word == "left" and before and before[-1] in {"is", "was", "have", "has", "no", "nothing", "he", "she", "they"}:
        return False
    if word == "right" and m.group(0).strip() == "right":
        if before and before[-1] in {"all", "is", "that", "exactly"}:
            return False
        if _DIR_NOUN_BLOCK.match(text[m.end() :]):
            return False
    return True


def _is_final(m: re.Match) -> bool:
    return m.group(0).startswith(("not ", "too ", "less ", "so ", "overly ", "way too ", "much too "))


def _negated(clause: str, at: int) -> bool:
    before = clause[:at].split()[-3:]
    return any(tok in _NEGATION for tok in before)


def _negate(cue: _Cue) -> _Cue | None:
    """'do not get closer' keeps the distance; 'not close' means further; 'not on the left' means centred."""
    if cue.mode == "keep":
        return None
    if cue.component == "rho":
        if cue.mode == "absolute":
            return _Cue("rho", "relative", -cue.sign, cue.at)
        return _Cue("rho", "keep", 0.0, cue.at)
    if cue.mode == "absolute" or (cue.mode == "decide" and cue.score <= 0):
        return _Cue("theta", "absolute", 0.0, cue.at) if cue.sign != 0 else None
    return _Cue("theta", "keep", 0.0, cue.at)


def _blank(text: str, start: int, end: int) -> str:
    return text[:start] + " " * (end - start) + text[end:]
