"""Every relative link in the repository's Markdown leads somewhere: the file exists, and an anchor names a heading
of the file it points into (as GitHub makes heading anchors)."""

import collections
import functools
import re
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
LINK = re.compile(r"\]\(([^)\s]+)\)")  # [text](target) and ![alt](target)


def heading_anchor(heading: str) -> str:
    """GitHub's anchor for a heading: lower case, punctuation dropped (word characters, spaces and hyphens kept),
    spaces as hyphens."""
    return re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")


def _prose(text: str) -> list[str]:
    """The lines outside fenced code blocks."""
    lines, fenced = [], False
    for line in text.splitlines():
        if line.startswith("```"):
            fenced = not fenced
        elif not fenced:
            lines.append(line)
    return lines


@functools.cache  # one read a file, however many links point into it
def anchors(path: Path) -> set[str]:
    """The anchors of ``path``'s headings; a repeated one gets -1, -2, ... as on GitHub."""
    seen, out = collections.Counter(), set()
    for line in _prose(path.read_text()):
        m = re.match(r"#{1,6} (.*)", line)
        if m:
            a = heading_anchor(m.group(1))
            out.add(f"{a}-{seen[a]}" if seen[a] else a)
            seen[a] += 1
    return out


def test_heading_anchors_are_github_s():
    assert heading_anchor("Variants: Table 3's ablations and the ensembled-RL members") == \
        "variants-table-3s-ablations-and-the-ensembled-rl-members"
    assert heading_anchor("### `hievt-search`: search reflexes (not in the paper)".lstrip("# ")) == \
        "hievt-search-search-reflexes-not-in-the-paper"
    assert heading_anchor("Network (`hievt/agap/networks.py`, Tables 7–8)") == "network-hievtagapnetworkspy-tables-78"


MARKDOWN = subprocess.run(["git", "ls-files", "*.md"], cwd=REPO, capture_output=True, text=True,
                          check=True).stdout.split()


@pytest.mark.parametrize("name", MARKDOWN)
def test_relative_links_lead_somewhere(name):
    path, broken = REPO / name, []
    for target in LINK.findall("\n".join(_prose((REPO / name).read_text()))):
        if re.match(r"[a-z]+:", target):  # http:, https:, mailto:
            continue
        file, _, anchor = target.partition("#")
        linked = path.parent / file if file else path
        if not linked.exists():
            broken.append(f"{target}: no such file")
        elif anchor and linked.suffix == ".md" and anchor not in anchors(linked):
            broken.append(f"{target}: no such heading in {linked.relative_to(REPO)}")
    assert not broken, broken
