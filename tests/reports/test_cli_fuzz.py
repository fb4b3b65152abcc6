"""A fuzz test of the whole CLI. Hypothesis takes a valid command line of every
subcommand and mutates one thing: an option's value (huge or negative integers, NaN, garbage,
deeply nested or huge formulas), the MODEL, FORMULA or a file argument (missing, a folder,
truncated, binary garbage, absurd sizes), a dropped required option or an unknown one.

Every run must end with exit code 0, 1 or 2 and no traceback; a failed run leaves no partial
output (no new files in its ``--out``, no temporary files); every exit-2 message names the
offending argument (its option, its metavar, the file, or a piece of the bad value); and no run
writes into a folder that holds another run (an ``--out`` pointed at a learning run is refused
and the run's files stay as they were).

The CLI runs in-process (``secplan.reports.cli.main``) on a 3 x 4 grid, so the few dozen
examples take well under a minute. ``reproduce`` is only given mutations that must fail (a
valid one would run the whole pipeline), and so is ``sweep`` (a valid one starts a Dask cluster).
"""

from __future__ import annotations

import contextlib
import io
import itertools
import shutil
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from secplan.reports.cli import main

pytestmark = pytest.mark.slow

TINY = (Path(__file__).resolve().parents[1] / "models" / "data" / "tiny_3x4.toml").read_text()

HUGE = [str(2**63), str(10**40), "-" + str(10**30), "99999999999999999999999999999999999999"]
INT_BAD = ["-1", "-7", "abc", "", "1.5", "0x10", "1e3", *HUGE]
INT_OK = ["1", "3"]
FLOAT_BAD = ["nan", "inf", "-0.5", "2", "1e309", "x", "", "-inf"]
FORMULA_BAD = ["", "   ", "G (g &", "zz", "g U", "F[3..1] g", "X " * 600 + "g", "F !" * 200 + "g",
               "(" * 1200 + "g" + ")" * 1200, "g & " * 6000 + "g", "F[0..99999999999999999999] g",
               "X[99999999999] g", "G F", '"unterminated', "g & & g", "\x00", "F g \u00e9"]
FORMULA_OK = ["GF g", "F g & G !x", "X " * 50 + "g"]
TRIPLE_BAD = ["1,1,1", "0,0.5,0.5", "nan,0.9,0.9", "a,b,c", "0.9,0.9", "", "0.9,0.9,0.9,0.9",
              "1e400,0.5,0.5"]


class Files:
    """The fixture folder: good and damaged inputs, and fresh output paths."""

    def __init__(self, root: Path):
        self.root = root
        self.tiny = str(root / "tiny.toml")
        (root / "tiny.toml").write_text(TINY)
        self._n = itertools.count()
        self.strategy = str(root / "strategy")
        assert main(["learn", self.tiny, "--episodes", "2", "--steps", "4", "--checkpoints", "1",
                     "--out", self.strategy]) == 0
        self.strategy_files = _tree(Path(self.strategy))
        self.sweep = str(root / "sweep.toml")
        (root / "sweep.toml").write_text('seeds = 1\nmodels = ["tiny.toml"]\n[grid]\npreset = "paper"\n'
                                         "episodes = 2\nsteps = 4\n")
        bad = root / "bad"
        bad.mkdir()
        (bad / "truncated.toml").write_text(TINY[: len(TINY) // 2])
        (bad / "garbage.toml").write_bytes(b"\xff\xfe\x00\x01garbage\x80")
        (bad / "hugeshape.toml").write_text(TINY.replace("[3, 4]", "[99999999999999999999, 1]"))
        (bad / "bigshape.toml").write_text(TINY.replace("[3, 4]", "[3000, 3000]"))
        (bad / "badlabel.toml").write_text(TINY.replace("[[0, 3]]", "[[0, 99999999999999999999]]"))
        (bad / "badprism.prism").write_text("smg\nplayer p\n  [a]\nendplayer\nmodule m\n  s : [0..1] init 0;\n"
                                            "  [a] s=0 -> (s'=1)\nendmodule\n")
        (bad / "trunc.hoa").write_text("HOA: v1\nStates: 2\nStart: 0\nAP: 1 \"g\"\nAcceptance: 2 Fin(0)")
        (bad / "garbage.hoa").write_bytes(b"\x00\x01\x02HOA")
        (bad / "dir.toml").mkdir()
        sd = bad / "strategy-garbage"
        sd.mkdir()
        (sd / "manifest.json").write_text("{")
        (sd / "strategy.npz").write_bytes(b"PK\x03\x04junk")
        st2 = bad / "strategy-truncated"
        shutil.copytree(self.strategy, st2)
        (st2 / "strategy.npz").write_bytes((st2 / "strategy.npz").read_bytes()[:200])
        self.bad_models = [str(bad / n) for n in ("truncated.toml", "garbage.toml", "hugeshape.toml",
                                                   "bigshape.toml", "badlabel.toml", "badprism.prism",
                                                   "dir.toml")] + [str(root / "missing.toml"), "no-such-case"]
        self.bad_hoa = [str(bad / "trunc.hoa"), str(bad / "garbage.hoa"), str(root / "missing.hoa"), str(bad)]
        self.bad_strategies = [str(sd), str(st2), str(root / "missing-dir"), str(bad / "trunc.hoa")]

    def fresh(self, suffix: str = "") -> str:
        return str(self.root / "out" / f"o{next(self._n)}{suffix}")


def _tree(d: Path) -> dict[str, bytes]:
    return {str(p.relative_to(d)): p.read_bytes() for p in sorted(d.rglob("*")) if p.is_file()}


def bases(F: Files) -> dict[str, list[str]]:
    """A valid command line per subcommand (``reproduce``'s is valid too, but only ever mutated)."""
    return {
        "show": ["show", F.tiny, "--out", F.fresh(".png")],
        "translate": ["translate", "GF g & FG !x"],
        "solve": ["solve", F.tiny, "--json"],
        "learn": ["learn", F.tiny, "--episodes", "2", "--steps", "4", "--checkpoints", "1", "--seed", "1",
                  "--out", F.fresh()],
        "evaluate": ["evaluate", F.tiny, "--strategy", F.strategy],
        "reproduce": ["reproduce", F.tiny, "--seeds", "0", "--out", F.fresh()],
        "sweep": ["sweep", F.sweep, "--out", F.fresh()],
        "ids-analysis": ["ids-analysis", "--window", "4", "--max-anomalies", "1", "--p", "0.1"],
    }


# option -> (bad values, good values); a good value never reaches reproduce
def pools(F: Files) -> dict[str, tuple[list[str], list[str]]]:
    return {
        "--episodes": (INT_BAD + ["0"], INT_OK), "--steps": (INT_BAD + ["0"], INT_OK),
        "--checkpoints": (INT_BAD + ["0"], INT_OK), "--seed": (INT_BAD, INT_OK),
        "--seeds": (INT_BAD, []), "--window": (INT_BAD + ["0"], INT_OK),
        "--max-anomalies": (INT_BAD, INT_OK), "--p": (FLOAT_BAD, ["0.5", "0", "1"]),
        "--max-states": (INT_BAD + ["0", "1"], ["100000"]),
        "--anneal-episodes": (INT_BAD + ["0"], []),
        "--formula": (FORMULA_BAD, FORMULA_OK), "--discounts": (TRIPLE_BAD, ["0.9,0.8,0.7"]),
        "--anneal-from": (TRIPLE_BAD, []), "--ids": (["nope", ""], ["reference"]),
        "--backend": (["nope"], []), "--format": (["xml"], ["json"]), "--budget": (["huge"], []),
        "--automaton": (F.bad_hoa, []), "--strategy": (F.bad_strategies, []),
        "--controller": (["nobody"], []),
        "--workers": (["0", "-1", "abc", "", "1.5", "-" + str(10**30)], []),
    }


# options a subcommand has, beyond its base line (added with a value from the pools)
EXTRA = {
    "show": ["--ids"],
    "translate": ["--backend", "--format"],
    "solve": ["--formula", "--automaton", "--ids", "--max-states", "--controller"],
    "learn": ["--formula", "--discounts", "--anneal-from", "--anneal-episodes", "--max-states", "--ids"],
    "evaluate": ["--formula", "--max-states", "--ids"],
    "reproduce": ["--formula", "--budget", "--ids", "--max-states", "--backend"],
    "ids-analysis": [],
    "sweep": ["--workers"],
}
POSITIONAL = {"show": "MODEL", "solve": "MODEL", "learn": "MODEL", "evaluate": "MODEL", "reproduce": "CASE",
              "translate": "FORMULA", "sweep": "SPEC.toml"}
OCCUPIED = ("learn", "reproduce", "sweep")  # --out is a folder: pointed at a learning run, it must be refused
REQUIRED = {"learn": ["--out"], "evaluate": ["--strategy"], "reproduce": ["--out"], "sweep": ["--out"],
            "ids-analysis": ["--window", "--max-anomalies", "--p"]}


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    return Files(tmp_path_factory.mktemp("fuzz"))


def _joined(argv: list[str], flag: str) -> list[str]:
    i = argv.index(flag)
    return argv[:i] + [f"{flag}={argv[i + 1]}"] + argv[i + 2:]


@st.composite
def command_lines(draw, F: Files):
    """(argv, what was mutated, the mutated value or path, whether the line must fail)."""
    cmd = draw(st.sampled_from(sorted(bases(F))))
    argv = bases(F)[cmd]
    P = pools(F)
    kinds = (["value", "drop", "unknown"] + (["positional"] if cmd in POSITIONAL else [])
             + (["occupied"] if cmd in OCCUPIED else []))
    kind = draw(st.sampled_from(kinds))
    must_fail = cmd in ("reproduce", "sweep")
    if kind == "occupied":
        return _plain_set(argv, "--out", F.strategy), "--out", F.strategy, True
    if kind == "value":
        flags = [a for a in argv if a.startswith("--") and a in P] + EXTRA[cmd]
        if not flags:
            kind = "unknown"
        else:
            flag = draw(st.sampled_from(sorted(set(flags))))
            bad, good = P[flag]
            if cmd == "evaluate" and flag == "--formula":  # the strategy belongs to the model's formula
                good = ["GF g & G !x"]
            value = draw(st.sampled_from(bad + ([] if must_fail else good)))
            return _joined(_plain_set(argv, flag, value), flag), flag, value, value in bad
    if kind == "positional":
        if cmd == "translate":  # any proposition is fine without a model
            bad_here = [f for f in FORMULA_BAD if f != "zz"]
            value = draw(st.sampled_from(bad_here + FORMULA_OK + ["zz"]))
            bad = value in bad_here
        else:
            value = draw(st.sampled_from(F.bad_models))
            bad = True
        out = list(argv)
        out[1] = value
        return out, POSITIONAL[cmd], value, bad
    if kind == "drop" and REQUIRED.get(cmd):
        flag = draw(st.sampled_from(REQUIRED[cmd]))
        i = argv.index(flag)
        return argv[:i] + argv[i + 2:], flag, "", True
    return argv + ["--no-such-option", "1"], "--no-such-option", "1", True


def _plain_set(argv: list[str], flag: str, value: str) -> list[str]:
    out = list(argv)
    if flag in out:
        out[out.index(flag) + 1] = value
    else:
        out += [flag, value]
    return out


def _run(argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(argv)
        except SystemExit as exc:  # argparse
            code = exc.code if isinstance(exc.code, int) else 2
    return code, out.getvalue(), err.getvalue()


def _names(err: str, what: str, value: str) -> bool:
    """The message names the option/metavar, the file, or shows a piece of the bad value."""
    if what in err or (what == "CASE" and "MODEL" in err):
        return True
    if value and (value in err or repr(value)[1:-1] in err
                  or Path(value).name in err and len(Path(value).name) > 3):
        return True
    text = err.split("error:", 1)[-1]
    return len(value) >= 10 and any(text[i:i + 10] in value for i in range(max(0, len(text) - 10)))


def _outputs(argv: list[str]) -> list[Path]:
    paths = []
    for a in argv:
        if a.startswith("--out="):
            paths.append(Path(a.split("=", 1)[1]))
    for a, b in zip(argv, argv[1:]):
        if a == "--out":
            paths.append(Path(b))
    return paths


@settings(max_examples=45, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(data=st.data())
def test_cli_never_tracebacks_and_names_what_is_wrong(files, data):
    argv, what, value, must_fail = data.draw(command_lines(files))
    code, out, err = _run(argv)
    shown = f"argv={[a[:80] for a in argv]}\nexit {code}\nstderr: {err[-1500:]}"
    assert code in (0, 1, 2), shown
    assert "Traceback" not in err and "internal error" not in err, shown
    if must_fail:
        assert code == 2, shown
    if code == 2:
        assert _names(err, what, value), shown
        assert len(err) < 2000, shown  # no 100 KB formula echoed back
    if code != 0:
        for p in _outputs(argv):
            if p != Path(files.strategy):
                assert not p.exists() or (p.is_dir() and not any(p.iterdir())), shown
    assert _tree(Path(files.strategy)) == files.strategy_files, shown
    assert not list(files.root.rglob(".tmp-*")), shown


@pytest.mark.parametrize("cmd", OCCUPIED)
def test_no_command_writes_into_a_folder_that_holds_another_run(files, cmd):
    """Every base line with its ``--out`` pointed at a learning run: refused naming ``--out``, and
    the run's files are as they were (the fuzzer draws this too, but not for every command)."""
    argv = _plain_set(bases(files)[cmd], "--out", files.strategy)
    code, _, err = _run(argv)
    assert code == 2 and f"--out {files.strategy}: holds a " in err, err
    assert _tree(Path(files.strategy)) == files.strategy_files
