# SPDX-License-Identifier: GPL-3.0-or-later
"""Every relative link in README.md and docs/ points to a file of the
repository, and every #anchor to a heading of the page it names, so the
documentation works from a fresh clone (no network: web links are not
followed)."""

import pathlib
import re
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


_FENCE = re.compile(r"^(```|~~~)")
_CODE_SPAN = re.compile(r"`+[^`]*`+")
# [text](target) and ![alt](target); the text may hold one level of brackets.
_LINK = re.compile(r"!?\[(?:[^\[\]]|\[[^\[\]]*\])*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
_HEADING = re.compile(r"^#{1,6}\s+(.*?)\s*#*\s*$")


def _pages():
    pages = [ROOT / "README.md"] + sorted((ROOT / "docs").rglob("*.md"))
    return [p for p in pages if p.is_file()]


def _prose_lines(path):
    """The lines of a Markdown file outside fenced code blocks."""
    fenced = False
    for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
        if _FENCE.match(line.strip()):
            fenced = not fenced
            continue
        if not fenced:
            yield number, line


def links(path):
    """(line number, target) of every link outside code."""
    for number, line in _prose_lines(path):
        for match in _LINK.finditer(_CODE_SPAN.sub("", line)):
            yield number, match.group(1)


def anchors(path):
    """The anchors GitHub gives the headings of a Markdown file."""
    seen = {}
    result = set()
    for _, line in _prose_lines(path):
        match = _HEADING.match(line)
        if not match:
            continue
        text = re.sub(r"!?\[([^\]]*)\]\([^)]*\)", r"\1", match.group(1))  # link text only
        slug = re.sub(r"[^\w\- ]", "", text.lower()).replace(" ", "-")
        count = seen.get(slug, 0)
        seen[slug] = count + 1
        result.add(slug if count == 0 else "%s-%d" % (slug, count))
    return result


def _relative(target):
    return not re.match(r"^[a-zA-Z][a-zA-Z0-9+.-]*:", target)  # http:, https:, mailto:


def broken_links(path):
    problems = []
    for number, target in links(path):
        if not _relative(target):
            continue
        file_part, _, fragment = target.partition("#")
        where = "%s:%d: %s" % (path.relative_to(ROOT), number, target)
        linked = (path.parent / file_part).resolve() if file_part else path
        try:
            linked.relative_to(ROOT)
        except ValueError:
            problems.append(where + " (outside the repository)")
            continue
        if not linked.exists():
            problems.append(where + " (no such file)")
            continue
        if fragment and linked.suffix == ".md" and fragment not in anchors(linked):
            problems.append(where + " (no heading with that anchor)")
    return problems


@pytest.mark.parametrize("page", _pages(), ids=lambda p: str(p.relative_to(ROOT)))
def test_relative_links_resolve(page):
    assert broken_links(page) == []


def test_the_checker_finds_broken_links(tmp_path, monkeypatch):
    """The checker itself: a missing file, a missing anchor and a link out of
    the repository are reported; web links, code and good links are not."""
    monkeypatch.setattr(sys.modules[__name__], "ROOT", tmp_path)
    (tmp_path / "docs").mkdir()
    (tmp_path / "docs" / "a.md").write_text("# Title\n\n## Some `code`: here\n", encoding="utf-8")
    page = tmp_path / "README.md"
    page.write_text(
        "[ok](docs/a.md) [ok](docs/a.md#title) [ok](docs/a.md#some-code-here) [ok](#top)\n"
        "[web](https://example.org/missing) `[code](missing.md)`\n"
        "```\n[fenced](missing.md)\n```\n"
        "# Top\n"
        "[missing](docs/b.md) [bad anchor](docs/a.md#nope) [outside](../x.md)\n"
        "![image](docs/missing.png)\n",
        encoding="utf-8")
    problems = broken_links(page)
    assert [p.split(": ", 1)[1] for p in problems] == [
        "docs/b.md (no such file)",
        "docs/a.md#nope (no heading with that anchor)",
        "../x.md (outside the repository)",
        "docs/missing.png (no such file)",
    ]


def test_every_page_is_linked_from_the_readme_or_the_docs():
    """No page of docs/ is an orphan that a reader cannot reach from the README."""
    reached, todo = set(), [ROOT / "README.md"]
    while todo:
        page = todo.pop()
        if page in reached or not page.is_file():
            continue
        reached.add(page)
        for _, target in links(page):
            file_part = target.partition("#")[0]
            if _relative(target) and file_part.endswith(".md"):
                todo.append((page.parent / file_part).resolve())
    orphans = [str(p.relative_to(ROOT)) for p in _pages() if p.resolve() not in reached]
    assert orphans == []
