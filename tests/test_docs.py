"""The documentation's links hold: the MkDocs site (mkdocs.yml, docs/) builds with --strict, which
fails on a link to a page or an anchor that does not exist; README.md and CONTRIBUTING.md, which
lie outside docs/ and so outside MkDocs' check, have every relative link and anchor checked here,
with the anchors GitHub gives their headings (where they are read)."""
import os
import re
import shutil
import subprocess
import sys

import pytest
from conftest import ROOT

TOP_LEVEL_PAGES = ["README.md", "CONTRIBUTING.md"]

_FENCE = re.compile(r"^\s*(```|~~~)")
_HEADING = re.compile(r"^ {0,3}(#{1,6})\s+(.*?)\s*#*\s*$")
# [text](target) and ![alt](target); the target up to the first space or closing parenthesis
_LINK = re.compile(r"!?\[(?:[^\]\\]|\\.)*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
_CODE_SPAN = re.compile(r"(`+)(?:.|\n)*?\1")


def _prose_lines(text):
    """The lines outside fenced code blocks, with their numbers (1-based)."""
    inside = False
    for number, line in enumerate(text.split("\n"), start=1):
        if _FENCE.match(line):
            inside = not inside
            continue
        if not inside:
            yield number, line


def github_anchor(heading: str) -> str:
    """The anchor GitHub gives a heading: the text without its inline markup, lower case, every
    character but letters, digits, '_', '-' and spaces dropped, each space a '-'."""
    text = re.sub(r"!?\[([^\]]*)\]\([^)]*\)", r"\1", heading)   # a link: its text
    text = text.replace("`", "").replace("*", "")
    text = re.sub(r"<[^>]+>", "", text)
    text = re.sub(r"[^\w\- ]", "", text.strip().lower())
    return text.replace(" ", "-")


def anchors_of(path: str) -> set:
    """Every anchor of a Markdown file's headings, a repeated one with -1, -2, ... as GitHub
    numbers them."""
    with open(path, encoding="utf-8") as f:
        text = f.read()
    found, seen = set(), {}
    for _, line in _prose_lines(text):
        m = _HEADING.match(line)
        if m:
            anchor = github_anchor(m.group(2))
            count = seen.get(anchor, 0)
            seen[anchor] = count + 1
            found.add(anchor if count == 0 else f"{anchor}-{count}")
    return found


def broken_links(path: str) -> list:
    """'file:line: target: why' for every relative link of a Markdown file whose file, or whose
    anchor in a Markdown file, does not exist.  Links with a scheme (https:, mailto:) are not
    followed."""
    with open(path, encoding="utf-8") as f:
        text = f.read()
    base = os.path.dirname(os.path.abspath(path))
    problems = []
    for number, line in _prose_lines(text):
        for m in _LINK.finditer(_CODE_SPAN.sub("", line)):
            target = m.group(1)
            if re.match(r"^[a-zA-Z][a-zA-Z0-9+.-]*:", target):
                continue
            where = f"{os.path.relpath(path, ROOT)}:{number}: {target}"
            file_part, _, anchor = target.partition("#")
            resolved = os.path.normpath(os.path.join(base, file_part)) if file_part else path
            if not os.path.exists(resolved):
                problems.append(f"{where}: no such file {os.path.relpath(resolved, ROOT)}")
            elif anchor and resolved.endswith(".md") and anchor not in anchors_of(resolved):
                problems.append(f"{where}: {os.path.relpath(resolved, ROOT)} has no heading "
                                f"with the anchor #{anchor}")
    return problems


def mkdocs_build(config: str, site: str) -> subprocess.CompletedProcess:
    # not --quiet: it drops the warnings before --strict counts them, and the build passes
    return subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict",
                           "--config-file", config, "--site-dir", site],
                          capture_output=True, text=True, timeout=120)


@pytest.mark.slow
def test_the_site_builds_strictly_with_every_link_and_anchor_found(tmp_path):
    result = mkdocs_build(os.path.join(ROOT, "mkdocs.yml"), str(tmp_path / "site"))
    assert result.returncode == 0, result.stdout + result.stderr
    assert (tmp_path / "site" / "index.html").is_file()


@pytest.mark.slow
def test_the_strict_build_fails_on_a_broken_link_and_on_a_broken_anchor(tmp_path):
    """The validation settings of mkdocs.yml are what make --strict fail on links: a copy of the
    site with one broken link, and one with one broken anchor, must not build."""
    for broken in ["[gone](no-such-page.md)", "[gone](results.md#no-such-heading)"]:
        copy = tmp_path / ("anchor" if "#" in broken else "page")
        shutil.copytree(os.path.join(ROOT, "docs"), copy / "docs")
        shutil.copy(os.path.join(ROOT, "mkdocs.yml"), copy / "mkdocs.yml")
        with open(copy / "docs" / "index.md", "a", encoding="utf-8") as f:
            f.write(f"\n{broken}\n")
        result = mkdocs_build(str(copy / "mkdocs.yml"), str(copy / "site"))
        assert result.returncode != 0, f"the strict build passed with {broken}"
        assert broken.split("(")[1].rstrip(")").split("#")[-1] in result.stdout + result.stderr


@pytest.mark.parametrize("page", TOP_LEVEL_PAGES)
def test_every_relative_link_and_anchor_of_the_top_level_pages_exists(page):
    path = os.path.join(ROOT, page)
    assert os.path.isfile(path), f"{page} is missing"
    assert broken_links(path) == []


def test_the_link_checker_finds_a_missing_file_and_a_missing_anchor(tmp_path):
    (tmp_path / "docs").mkdir()
    (tmp_path / "docs" / "page.md").write_text("# A page\n\n## The `make run` target\n\n## Twice\n\n## Twice\n")
    page = tmp_path / "PAGE.md"
    page.write_text("# Top\n\n## Set-up, step by step\n\n"
                    "[ok](docs/page.md) [ok](docs/page.md#the-make-run-target) [ok](#set-up-step-by-step)\n"
                    "[ok](docs/page.md#twice-1) [ok](https://example.org/x.md) `[not a link](gone.md)`\n"
                    "```\n[in code](gone.md)\n```\n"
                    "[bad](docs/gone.md) [bad](docs/page.md#no-such) [bad](#nowhere)\n")
    problems = broken_links(str(page))
    assert len(problems) == 3, problems
    assert "docs/gone.md" in problems[0] and "no such file" in problems[0]
    assert "#no-such" in problems[1] and "#nowhere" in problems[2]
    assert all(p.split(":")[1] == "10" for p in problems)
