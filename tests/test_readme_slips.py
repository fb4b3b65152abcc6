"""What the README and the help texts say is true."""

import argparse
import fnmatch
import inspect
import re
import subprocess
from pathlib import Path

import numpy as np

from secplan.reports.cli import build_parser, main
from secplan.reports.commands._common import MODEL_HELP
from secplan.verify.automata.translator.normalform import Limits
from secplan.verify.problem import strategy_io
from secplan.verify.problem.problem import load_problem

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def test_write_greedy_is_documented_with_its_real_argument_order(tmp_path, capsys):
    call = re.search(r"write_greedy\(([^)]*)\)", README).group(1)
    names = [a.strip() for a in call.split(",")]
    params = list(inspect.signature(strategy_io.write_greedy).parameters)[:3]
    assert params == ["directory", "product", "values"] and names == ["DIR", "product", "values"]
    # and what it writes for load_problem's product is what evaluate reads
    product = load_problem("surveillance").product
    d = strategy_io.write_greedy(tmp_path / "greedy", product, np.zeros(product.num_states))
    assert main(["evaluate", "surveillance", "--strategy", str(d)]) == 0


def test_proposition_limit_is_documented():
    assert Limits().max_ap == 16 and "at most 16 atomic propositions" in README


def test_model_help_lists_every_model_kind():
    for suffix in (".toml", ".prism", ".smg"):
        assert suffix in MODEL_HELP


def test_readme_report_folders_are_ignored_by_git():
    folders = set(re.findall(r"--out (report-[a-z-]+)", README))
    assert folders
    in_git = subprocess.run(["git", "rev-parse"], cwd=ROOT, capture_output=True).returncode == 0
    patterns = [l.strip() for l in (ROOT / ".gitignore").read_text().splitlines() if l.strip()]
    for f in folders:
        if in_git:
            r = subprocess.run(["git", "check-ignore", "-q", f"{f}/index.html"], cwd=ROOT)
            assert r.returncode == 0, f
        else:  # an unpacked archive: read .gitignore's folder patterns
            assert any(fnmatch.fnmatch(f"/{f}/", p) for p in patterns if p.endswith("/")), f


def test_every_option_has_a_help_text():
    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    parsers = {name: p.build() for name, p in sub.choices.items()}  # each adds its arguments when built
    missing = [f"{name} {a.option_strings or a.dest}" for name, p in parsers.items() for a in p._actions
               if not a.help and not isinstance(a, argparse._HelpAction)]
    assert missing == [] and all(len(p._actions) > 1 for p in parsers.values())
