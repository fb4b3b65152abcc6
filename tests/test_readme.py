"""The README's Python example runs and prints the numbers its comments state (docs/style.md §12)."""

import contextlib
import io
import pathlib
import re
import shlex

README = pathlib.Path(__file__).resolve().parents[1] / "README.md"


def test_readme_python_example_prints_its_documented_numbers():
    text = README.read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert blocks, "the README has a Python example"
    code = blocks[0]
    expected = [m.group(1).split(":")[0].strip() for m in re.finditer(r"print\(.*\)\s+# (.+)", code)]
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, str(README), "exec"), {})
    assert out.getvalue().split() == expected == ["0.298917", "0.0"]


def test_readme_commands_name_real_subcommands():
    from secplan.reports.cli import build_parser

    text = README.read_text()
    commands = re.findall(r"^secplan ([a-z-]+)", text, re.M)
    assert {"show", "translate", "solve", "learn", "evaluate", "reproduce", "ids-analysis"} <= set(commands)
    parser = build_parser()
    for line in re.findall(r"^(secplan [^#\n]+)", text, re.M):
        args = shlex.split(line)[1:]
        parser.parse_args(args)  # every documented command line parses
