"""The repository explains itself: what docstrings, comments and docs/ point to exists.

- every module path a package docstring names (``secplan.verify.problem.product.Product``) is
  written in full and resolves to a module or an attribute, and so does every ``secplan.`` path in
  docs/*.md and the README;
- every citation "docs/NAME.md §n" in the code names a file of docs/ and a numbered section of it;
- every repository path that docs/*.md and the README name in backquotes exists;
- nothing cites the design notes that are not shipped (DESIGN §n, STYLE n, shared/notes/...);
- the ``--max-states`` help states the memory that the size check itself reports.
"""

import ast
import importlib
import io
import re
import subprocess
import tokenize
from pathlib import Path

import pytest
from secplan_testkit.modules import installed_modules

ROOT = Path(__file__).resolve().parents[1]
DOCS = sorted((ROOT / "docs").glob("*.md"))
# a dotted path that starts with a layer (or secplan. and a layer), not part of a longer name,
# a file path or a URL
MODULE_PATH = re.compile(r"(?<![\w./-])((?:secplan\.)?(?:models|verify|learning|reports)\.[A-Za-z_]\w*(?:\.[A-Za-z_]\w*)*)")
CITATION = re.compile(r"docs/(\w+\.md)((?:(?:,? ?| ?- ?)§\d+(?:\.\d+)?)+)")
HEADING = re.compile(r"^#{2,3} (\d+(?:\.\d+)?)\.? ", re.M)
REPO_PATH = re.compile(r"`((?:models|verify|learning|reports|src|tests|benchmarks|examples|docs)/[\w/.-]+)`")
UNSHIPPED = re.compile(r"DESIGN §|DESIGN\.md|STYLE \d|shared/notes|notes/(storm|learning-quality|code-review)")


def _docstrings(path: Path) -> list[tuple[int, str]]:
    """(line, text) of every string statement of a module: module, class, function and attribute
    docstrings."""
    tree = ast.parse(path.read_text())
    return [(node.lineno, node.value.value) for node in ast.walk(tree)
            if isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant) and isinstance(node.value.value, str)]


def _resolves(dotted: str) -> bool:
    parts = dotted.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        for name in parts[i:]:
            if not hasattr(obj, name):
                return False
            obj = getattr(obj, name)
        return True
    return False


def _tracked(*patterns: str) -> list[Path]:
    out = subprocess.run(["git", "ls-files", *patterns], cwd=ROOT, capture_output=True, text=True)
    if out.returncode != 0:  # an unpacked archive: walk the folders instead
        return sorted(p for pat in patterns for p in ROOT.rglob(pat) if ".venv" not in p.parts)
    return [ROOT / line for line in out.stdout.split()]


def _comments_and_strings(path: Path) -> list[tuple[int, str]]:
    tokens = tokenize.generate_tokens(io.StringIO(path.read_text()).readline)
    return [(t.start[0], t.string) for t in tokens if t.type in (tokenize.COMMENT, tokenize.STRING)]


def test_the_checks_see_what_they_check():
    # the patterns find what they are for (a check that matches nothing would pass vacuously)
    assert [m.group(1) for m in MODULE_PATH.finditer("see :mod:`verify.product` and secplan.models.game.Game, "
                                                     "not verify/problem/product.py")] == [
        "verify.product", "secplan.models.game.Game"]
    assert CITATION.search("(docs/semantics.md §3-§4)").group(2) == " §3-§4"
    assert re.findall(r"§(\d+(?:\.\d+)?)", CITATION.search("docs/cli.md §2, §3.1.").group(2)) == ["2", "3.1"]
    assert not _resolves("secplan.verify.product.Product") and _resolves("secplan.verify.problem.product.Product")
    assert len(DOCS) >= 3


@pytest.mark.parametrize("name", installed_modules())
def test_docstring_module_paths_are_written_in_full_and_exist(name):
    path = Path(importlib.import_module(name).__file__)
    bad = []
    for line, text in _docstrings(path):
        for m in MODULE_PATH.finditer(text):
            dotted = m.group(1)
            if not dotted.startswith("secplan."):
                bad.append(f"{path.name}:{line}: {dotted} (write secplan.{dotted})")
            elif not _resolves(dotted):
                bad.append(f"{path.name}:{line}: {dotted} does not exist")
    assert bad == []


def test_module_paths_in_docs_and_readme_exist():
    bad = []
    for doc in [*DOCS, ROOT / "README.md"]:
        for m in MODULE_PATH.finditer(doc.read_text()):
            if m.group(1).startswith("secplan.") and not _resolves(m.group(1)):
                bad.append(f"{doc.name}: {m.group(1)}")
    assert bad == []


def test_docs_citations_name_existing_sections():
    sections = {doc.name: set(HEADING.findall(doc.read_text())) for doc in DOCS}
    cited, bad = 0, []
    for path in _tracked("*.py", "*.md"):
        if path.name == "test_docs.py":  # its own examples of citations
            continue
        for line, text in _comments_and_strings(path) if path.suffix == ".py" else [(0, path.read_text())]:
            for m in CITATION.finditer(text):
                for number in re.findall(r"§(\d+(?:\.\d+)?)", m.group(2)):
                    cited += 1
                    if number not in sections.get(m.group(1), set()):
                        bad.append(f"{path.relative_to(ROOT)}:{line}: docs/{m.group(1)} §{number}")
    assert bad == [] and cited > 50


def test_repository_paths_in_docs_and_readme_exist():
    missing = [f"{doc.name}: {p}" for doc in [*DOCS, ROOT / "README.md"]
               for p in REPO_PATH.findall(doc.read_text()) if not (ROOT / p).exists()]
    assert missing == []


def test_nothing_cites_unshipped_notes():
    found = [f"{path.relative_to(ROOT)}:{i}" for path in [*_tracked("*.py"), ROOT / "README.md", *DOCS]
             for i, line in enumerate(path.read_text().splitlines(), 1) if UNSHIPPED.search(line)
             and path.name != "test_docs.py"]
    assert found == []


def test_max_states_help_states_the_memory_the_size_check_reports():
    from secplan.reports.cli import build_parser
    from secplan.verify.problem.problem import DEFAULT_MAX_STATES, ProductTooLarge, check_product_size

    solve = next(a for a in build_parser()._subparsers._group_actions[0].choices["solve"].build()._actions
                 if "--max-states" in a.option_strings)
    help_text = " ".join(solve.help.split())
    assert f"default {DEFAULT_MAX_STATES:,}," in help_text
    with pytest.raises(ProductTooLarge) as err:
        check_product_size(DEFAULT_MAX_STATES, 2, max_states=DEFAULT_MAX_STATES)
    # the error prices 2 x the default; the help prices the default itself
    twice = float(re.search(r"about ([\d.]+) GB", str(err.value)).group(1))
    assert f"about {twice / 2:.0f} GB" in help_text
