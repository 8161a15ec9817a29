"""Every reference in the repository resolves inside it: a fresh clone has only what is tracked.

Every tracked text file (Python, Markdown, TOML, cfg, the Makefile) is searched for paths that
leave the repository; every relative Markdown link of README.md and docs/*.md must name a file of
the repository and, when it names a heading, a heading of that file.
"""

import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: References that only resolve on the machine where the project was written. Spelled in pieces
#: so that this file does not match itself.
OUTSIDE = ["../" + "shared", "physics" + "-notes.md", "shared" + "/"]
TEXT = (".py", ".md", ".toml", ".cfg")


def _tracked() -> list[Path]:
    try:
        out = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout
        names = out.splitlines()
    except (OSError, subprocess.CalledProcessError):  # not a git checkout: every file
        names = [str(p.relative_to(ROOT)) for p in ROOT.rglob("*") if p.is_file() and ".git" not in p.parts]
    return [ROOT / n for n in names if n.endswith(TEXT) or Path(n).name == "Makefile"]


def test_no_tracked_file_points_outside_the_repository():
    found = []
    for path in _tracked():
        if not path.is_file():
            continue
        for i, line in enumerate(path.read_text(encoding="utf-8", errors="replace").splitlines(), 1):
            for ref in OUTSIDE:
                if ref in line:
                    found.append(f"{path.relative_to(ROOT)}:{i}: {ref}")
    assert not found, "references that leave the repository:\n" + "\n".join(found)


def _slug(heading: str) -> str:
    """GitHub's anchor of a Markdown heading."""
    text = re.sub(r"[`*_]", "", heading.strip().lower())
    text = re.sub(r"[^\w\- ]", "", text)
    return text.replace(" ", "-")


def _anchors(path: Path) -> set[str]:
    text = re.sub(r"```.*?```", "", path.read_text(encoding="utf-8"), flags=re.DOTALL)
    return {_slug(m.group(1)) for m in re.finditer(r"^#{1,6}\s+(.*)$", text, flags=re.MULTILINE)}


DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_relative_markdown_link_resolves(doc):
    bad = []
    text = re.sub(r"```.*?```", "", doc.read_text(encoding="utf-8"), flags=re.DOTALL)
    for target in LINK.findall(text):
        if re.match(r"^[a-z]+:", target):  # http:, https:, mailto:
            continue
        file, _, anchor = target.partition("#")
        path = (doc.parent / file).resolve() if file else doc
        if not path.exists() or ROOT not in (path, *path.parents):
            bad.append(f"{target}: no such file in the repository")
        elif anchor and path.suffix == ".md" and anchor not in _anchors(path):
            bad.append(f"{target}: {path.name} has no heading #{anchor}")
    assert not bad, f"{doc.relative_to(ROOT)}:\n" + "\n".join(bad)
