"""The repository explains itself: no file points a reader at something outside it.

Every text file of the checkout (those git tracks or would track; without git, every file outside
.git, .venv, runs and caches) is searched for references a reader of the repository cannot follow:
a markdown document that is not in the repository, an item of a note kept elsewhere (a capitalised
note name with an item number), a directory beside the checkout, and issue-tracker references (an
issue by number, a link to an issue or pull request). A reason belongs in the code, the docs or the
commit message, in words.
"""

import re
import shutil
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
MARKDOWN_DOCUMENT = re.compile(r"[\w./-]*\b\w+\.md\b")
OUTSIDE_REFERENCES = re.compile(
    r"\b[A-Z]{4,} items?\s+\d+"  # an item of a note, cited by number
    r"|(?:\.\./)+(?!\.)[\w-]+/"  # a directory beside the checkout (or, from a sub-folder, a folder of it)
    r"|\bissues?\s*#?\s*\d+"  # an issue by its number
    r"|/(?:issues|pull)/\d+",  # a link to an issue or a pull request
    re.IGNORECASE,
)
NOT_THE_REPOSITORY = {".git", ".venv", ".pytest_cache", ".hypothesis", "__pycache__", "build", "runs",
                      "verification-report"}  # without git: what git keeps out or ignores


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


def _inside(reference, directory):
    """Whether a ``../`` reference made from ``directory`` (relative to the root) stays inside the checkout."""
    return directory is not None and (ROOT / directory / reference).resolve().is_relative_to(ROOT)


def outside_references(text, document_names, directory=None):
    """(line number, reference) of every reference to something outside the repository in ``text``;
    ``document_names`` are the names of the repository's files, against which a cited .md is looked up;
    ``directory`` is that of the file, from which a ``../`` reference (docs/ linking to ../notebooks/,
    say) may stay inside the repository."""
    found = []
    for number, line in enumerate(text.splitlines(), start=1):
        found += [(number, match.group()) for match in OUTSIDE_REFERENCES.finditer(line)
                  if not (match.group().startswith("../") and _inside(match.group(), directory))]
        if ".md" in line:  # in every match; the pattern itself is slow on the many lines without one
            found += [(number, name) for name in MARKDOWN_DOCUMENT.findall(line)
                      if Path(name).name not in document_names]
    return found


def test_the_patterns_find_what_they_are_for():
    document_names = {"README.md", "modelling.md", "REPORT.md"}
    # built from parts, so that this file does not itself hold the references it tests for
    number, note, beside = 12, "NOTES", "../" + "elsewhere/notes"
    for reference in (f"see {note}.md", f"Table 1 wall, {note} item {number}", f"in {beside}",
                      f"fixes issue {number}", f"see Issue #{number}", f"github.com/owner/repo/issues/{number}",
                      f"merged in /pull/{number}", "as docs/other" + ".md says"):
        assert outside_references(reference, document_names), reference
    assert outside_references("see ../" + "../elsewhere/", document_names, Path("docs"))
    assert not outside_references("see [the course](../notebooks/README.md)", document_names, Path("docs"))
    for innocent in ("decision 14 of docs/modelling.md", "its REPORT.md", "DIR/REPORT.md",
                     "see [the paper](verification/paper/REPORT.md)",
                     "no issue here", "issues with the clamp", "pull 3 rows", "Table 1 wall, item 3 of the list",
                     "cd ../main"):
        assert not outside_references(innocent, document_names), innocent


def test_no_file_refers_to_anything_outside_the_repository():
    files = repository_files()
    assert Path("README.md") in files and Path("sphref/cli.py") in files  # the listing found the checkout
    document_names = {path.name for path in files}
    found = [f"{path}:{number}: {reference}" for path in files
             if (text := text_of(path)) is not None
             for number, reference in outside_references(text, document_names, path.parent)]
    assert not found, "references to something outside the repository:\n" + "\n".join(found)
