"""The README and docs/ (issue 25, item 4): the README stays a start (at most 200 lines), every
relative link in it and in docs/*.md resolves to a file (and, with an anchor, to a heading of
that file), CI's test command is the README's marked line, and the README's study script and
its ``load_study`` example run as printed."""

from __future__ import annotations

import contextlib
import io
import re
import shutil
import subprocess
from pathlib import Path

import pytest

from kinematics.planning import PlanStatus

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
DOCS = sorted((ROOT / "docs").glob("*.md"))
PAGES = [README, *DOCS]
MARKER = "<!-- ci: test command -->"
MAX_README_LINES = 200

LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)\)")
FENCE = re.compile(r"^\s*(```|~~~)")


def _prose(text: str) -> list[str]:
    """The lines of a markdown page outside its fenced code blocks."""
    lines, fenced = [], False
    for line in text.splitlines():
        if FENCE.match(line):
            fenced = not fenced
            continue
        if not fenced:
            lines.append(line)
    return lines


def _slug(heading: str) -> str:
    """GitHub's anchor for a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = heading.strip().lower().replace("`", "")
    text = re.sub(r"[^\w\- ]", "", text)
    return text.replace(" ", "-")


def _anchors(page: Path) -> set[str]:
    seen: dict[str, int] = {}
    anchors = set()
    for line in _prose(page.read_text()):
        m = re.match(r"^#{1,6}\s+(.*?)\s*#*\s*$", line)
        if not m:
            continue
        slug = _slug(m.group(1))
        n = seen.get(slug, 0)
        seen[slug] = n + 1
        anchors.add(slug if n == 0 else f"{slug}-{n}")
    return anchors


def _links(page: Path) -> list[str]:
    return [m.group(1) for line in _prose(page.read_text()) for m in LINK.finditer(re.sub(r"`[^`]*`", "", line))]


def test_the_docs_pages_exist():
    names = {p.name for p in DOCS}
    for name in ("tutorial.md", "guide.md", "planner.md", "models.md", "benchmarks.md", "development.md",
                 "api.md", "sources.md"):
        assert name in names, f"docs/{name} is missing"


def test_readme_is_a_start():
    n = len(README.read_text().splitlines())
    assert n <= MAX_README_LINES, f"README.md has {n} lines; at most {MAX_README_LINES}: move the rest to docs/"


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_relative_link_resolves(page):
    broken = []
    for link in _links(page):
        if re.match(r"^[a-z][a-z0-9+.-]*:", link):          # http:, https:, mailto:
            continue
        path, _, anchor = link.partition("#")
        target = (page.parent / path).resolve() if path else page
        if not target.is_file():
            broken.append(f"{link} (no file {target.relative_to(ROOT) if ROOT in target.parents else target})")
        elif anchor and target.suffix == ".md" and anchor not in _anchors(target):
            broken.append(f"{link} (no heading #{anchor} in {target.name})")
    assert not broken, f"{page.name}: broken links: {broken}"


def test_readme_links_every_docs_page():
    linked = {(README.parent / link.partition("#")[0]).resolve() for link in _links(README)}
    missing = [p.name for p in DOCS if p.resolve() not in linked]
    assert not missing, f"README.md links no docs/{missing}"


# --------------------------------------------------------------------------- CI's test command
def _marked_command(text: str) -> str:
    lines = text.splitlines()
    at = [i for i, line in enumerate(lines) if line == MARKER]
    assert len(at) == 1, f"README.md must hold {MARKER!r} exactly once"
    i = at[0]
    assert lines[i + 1].startswith("```") and lines[i + 3] == "```", "the marker must precede a one-line block"
    return lines[i + 2]


def _ci_print(root: Path) -> subprocess.CompletedProcess:
    return subprocess.run(["bash", str(root / ".ci" / "run"), "--print-test-command"], capture_output=True,
                          text=True, timeout=60)


def test_ci_runs_the_readme_marked_test_command():
    command = _marked_command(README.read_text())
    assert "pytest" in command and "ruff check ." in command
    done = _ci_print(ROOT)
    assert done.returncode == 0, done.stderr
    assert done.stdout == command + "\n"
    quick_start = README.read_text().split("## Quick start", 1)[1].split("\n## ", 1)[0]
    assert MARKER in quick_start, "the test command belongs to the Quick start"


@pytest.mark.parametrize("readme", [
    "# cedo\n\n## Quick start\n\n```\npip install . && cedo run\n```\n",                    # no marker
    f"{MARKER}\n```\na\n```\n{MARKER}\n```\nb\n```\n",                                      # twice
    f"{MARKER}\n\n```\na\n```\n",                                                           # not followed by a block
    f"{MARKER}\n```\na\nb\n```\n",                                                          # more than one line
], ids=["missing", "twice", "no-block", "two-lines"])
def test_ci_fails_loudly_without_a_marked_command(tmp_path, readme):
    (tmp_path / ".ci").mkdir()
    shutil.copy(ROOT / ".ci" / "run", tmp_path / ".ci" / "run")
    (tmp_path / "README.md").write_text(readme)
    done = _ci_print(tmp_path)
    assert done.returncode != 0 and done.stdout == ""
    assert "ci: " in done.stderr and "README.md" in done.stderr


# --------------------------------------------------------------------------- the README's code runs
def _python_blocks(text: str) -> list[str]:
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


def test_the_readme_study_script_and_load_study_example_run(tmp_path, monkeypatch):
    blocks = _python_blocks(README.read_text())
    script = next(b for b in blocks if "STUDY = Study(" in b)
    example = next(b for b in blocks if "load_study(" in b)
    (tmp_path / "my_desk.py").write_text(script)
    monkeypatch.chdir(tmp_path)                         # the example loads "my_desk.py" from here
    namespace: dict = {}
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(example, "README.md", "exec"), namespace)  # noqa: S102 - the README's own example
    study, result = namespace["study"], namespace["result"]
    assert study.name == "my_desk" and namespace["workstation"].name == "workstation"
    assert len(result.evaluation.cases) == len(study.members) * len(study.tasks) == 4
    statuses = {s.value for s in PlanStatus}
    assert all(case.status in statuses for case in result.evaluation.cases)
    assert "accessibility" in out.getvalue()
