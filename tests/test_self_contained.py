"""The repository explains itself: no file points a reader at something outside it.

Every text file of the checkout (those git tracks or would track; without git, every file outside
.git, .venv, runs and caches) is searched for references a reader of the repository cannot follow:
documents kept elsewhere (DESIGN.md, STYLE.md, a shared directory beside the checkout) and
issue-tracker references (an issue by number, a link to an issue or pull request). A reason belongs
in the code, the docs or the commit message, in words. This file is left out: it names them.
"""

import re
import shutil
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
OUTSIDE_REFERENCES = re.compile(
    r"DESIGN\.md|STYLE\.md|\bDESIGN item"  # documents that are not in the repository, by name or item
    r"|\.\./shared"  # a directory beside the checkout
    r"|\bissues?\s*#?\s*\d+"  # "issue 12", "issue #12", "issues #3"
    r"|/(?:issues|pull)/\d+",  # a link to an issue or a pull request
    re.IGNORECASE,
)
NOT_THE_REPOSITORY = {".git", ".venv", ".pytest_cache", ".hypothesis", "__pycache__", "build", "runs",
                      "verification-report"}  # without git: what git keeps out or ignores
THIS_FILE = Path(__file__).resolve().relative_to(ROOT)


def repository_files():
    """Paths, relative to the root, of the files of the checkout: tracked and untracked but not ignored."""
    if shutil.which("git") and (ROOT / ".git").exists():
        listed = subprocess.run(["git", "ls-files", "--cached", "--others", "--exclude-standard", "-z"],
                                cwd=ROOT, capture_output=True, check=True).stdout
        return [Path(name) for name in listed.decode().split("\0") if name and (ROOT / name).is_file()]
    return [path.relative_to(ROOT) for path in ROOT.rglob("*") if path.is_file()
            and not any(part in NOT_THE_REPOSITORY or part.endswith(".egg-info")
                        for part in path.relative_to(ROOT).parts)]


def text_of(path):
    """The file's text, or None for a binary file (a figure, say)."""
    content = (ROOT / path).read_bytes()
    if b"\0" in content:
        return None
    try:
        return content.decode("utf-8")
    except UnicodeDecodeError:
        return None


def outside_references(text):
    """(line number, reference) of every reference to something outside the repository in ``text``."""
    return [(number, match.group()) for number, line in enumerate(text.splitlines(), start=1)
            for match in OUTSIDE_REFERENCES.finditer(line)]


def test_the_patterns_find_what_they_are_for():
    for reference in ("see DESIGN.md", "Table 1 wall, DESIGN item 1", "as STYLE.md says", "in ../shared/notes", "fixes issue 12",
                      "see Issue #7", "github.com/owner/repo/issues/3", "merged in /pull/41"):
        assert outside_references(reference), reference
    for innocent in ("decision 14 of docs/modelling.md", "no issue here", "issues with the clamp", "pull 3 rows"):
        assert not outside_references(innocent), innocent


def test_no_file_refers_to_anything_outside_the_repository():
    files = repository_files()
    assert Path("README.md") in files and Path("sphref/cli.py") in files  # the listing found the checkout
    found = [f"{path}:{number}: {reference}" for path in files if path != THIS_FILE
             and (text := text_of(path)) is not None for number, reference in outside_references(text)]
    assert not found, "references to something outside the repository:\n" + "\n".join(found)
