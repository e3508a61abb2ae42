"""Text normalisation shared by the parsers: one spelling for each word, clauses split."""

from __future__ import annotations

import re

_REPLACEMENTS = (
    (r"[\u2018\u2019\u02bc`]", "'"),
    (r"[\u201c\u201d]", '"'),
    (r"[\u2010-\u2015]", "-"),
    (r"\bcentr(e|es|ed|ing)\b", lambda m: "center" + {"e": "", "es": "s", "ed": "ed", "ing": "ing"}[m.group(1)]),
    (r"\bfarther\b", "further"),
    (r"\bfarthest\b", "furthest"),
    (r"\btowards\b", "toward"),
    (r"\b(left|right)wards\b", r"\1ward"),
    (r"\bmetres?\b", "meters"),
    (r"\bcentimetres?\b", "cm"),
    (r"\bwon't\b", "will not"),
    (r"\bcan't\b", "can not"),
    (r"n't\b", " not"),
    (r"'re\b", " are"),
    (r"\b(he|she|it|that|he's|there)'s\b", r"\1 is"),
    (r"'s\b", ""),
    (r"(?<=[a-z])-(?=[a-z])", " "),  # far-away, left-hand, close-up
)
_COMPILED = tuple((re.compile(p), r) for p, r in _REPLACEMENTS)
_CLAUSE_SPLIT = re.compile(r"[,;!?:()]+|\.(?!\d)|"
                           r"\b(?:and|but|then|while|whilst|though|although|yet|plus|also|instead)\b")
_NON_WORD = re.compile(r"[^a-z0-9\s'.]")


def normalise(text: str) -> str:
    """Lower case, one spelling per word (centre -> center, farther -> further), contractions opened."""
    out = text.lower()
    for pattern, repl in _COMPILED:
        out = pattern.sub(repl, out)
    return out


def clauses(text: str) -> list[str]:
    """Normalised clauses of ``text``; each is single-spaced, without punctuation."""
    parts = _CLAUSE_SPLIT.split(normalise(text))
    out = []
    for part in parts:
        words = _NON_WORD.sub(" ", part).replace("'", " ").split()
        if words:
            out.append(" ".join(words))
    return out


def words(text: str) -> list[str]:
    """Normalised words of ``text``, punctuation dropped."""
    return _NON_WORD.sub(" ", normalise(text)).replace("'", " ").replace(".", " ").split()
