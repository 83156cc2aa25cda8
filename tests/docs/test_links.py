"""Every relative link and image of README.md, docs/*.md and models/aero/README.md names a file
of the repository, and docs/index.md lists every page of docs/ (issue 30, item 4: the README's
sections moved to docs/ pages)."""

import re

import pytest

from tests.docs import shown

# [text](target) and ![alt](target), the target up to a space, a closing parenthesis or a title.
LINK = re.compile(r"!?\[[^\]]*\]\((?P<target>[^)\s]+)(?:\s+\"[^\"]*\")?\)")
URL = re.compile(r"^[a-z][a-z0-9+.-]*:")
PAGES = [*shown.documents(), shown.ROOT / "models" / "aero" / "README.md"]


def links(page) -> list[tuple[int, str]]:
    """(line number, target) of every link of `page` outside its fenced blocks and code spans."""
    found, fenced = [], False
    for number, line in enumerate(page.read_text(encoding="utf-8").splitlines(), 1):
        if shown.FENCE.match(line):
            fenced = not fenced
            continue
        if not fenced:
            found += [(number, m["target"]) for m in LINK.finditer(re.sub(r"`[^`]*`", "", line))]
    return found


def anchor(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation but `-` and `_` dropped, spaces to `-`."""
    return re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")


def anchors(page) -> set[str]:
    """The anchors of `page`'s headings outside its fenced blocks."""
    fenced, found = False, set()
    for line in page.read_text(encoding="utf-8").splitlines():
        if shown.FENCE.match(line):
            fenced = not fenced
        elif not fenced and line.startswith("#"):
            found.add(anchor(line.lstrip("#")))
    return found


@pytest.mark.parametrize("page", PAGES, ids=lambda page: str(page.relative_to(shown.ROOT)))
def test_every_relative_link_resolves_inside_the_repository(page):
    broken = []
    for number, target in links(page):
        if URL.match(target):
            broken.append(f"{page.relative_to(shown.ROOT)}:{number}: {target} (outside the repository)")
            continue
        path, _, fragment = target.partition("#")
        resolved = (page.parent / path).resolve() if path else page
        if not resolved.is_relative_to(shown.ROOT) or not resolved.exists():
            broken.append(f"{page.relative_to(shown.ROOT)}:{number}: {target}")
        elif fragment and resolved.suffix == ".md" and fragment not in anchors(resolved):
            broken.append(f"{page.relative_to(shown.ROOT)}:{number}: {target} (no such heading)")
    assert broken == []


def test_the_pattern_finds_the_links():
    readme = links(shown.ROOT / "README.md")
    assert any(target == "docs/index.md" for _, target in readme)
    assert any(target.startswith("docs/images/") for _, target in readme)
    assert any(target == "#the-two-commands" for _, target in readme)


def test_the_index_lists_every_page():
    listed = {target for _, target in links(shown.ROOT / "docs" / "index.md")}
    pages = {page.name for page in (shown.ROOT / "docs").glob("*.md")} - {"index.md"}
    assert sorted(pages - listed) == []
