"""The size of the product is estimated before anything large is built, the
refusal says how to raise the limit, long steps show progress on stderr, and large matrices are
not printed to the terminal."""

import importlib
import json
import os
import subprocess
import sys
import threading
import time

import pytest

from secplan.reports.cli import main
from secplan.reports.progress import phase

SPEC = """name = "big"
[grid]
shape = [{r}, {c}]
initial = [0, 0]
[labels]
g = [[0, 1]]
[formulas]
task = "GF g"
"""


def _spec(tmp_path, r, c):
    p = tmp_path / f"g{r}x{c}.toml"
    p.write_text(SPEC.format(r=r, c=c))
    return str(p)


def _run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    assert "Traceback" not in err
    return code, out, err


def test_mistyped_huge_shape_is_refused_at_once(tmp_path, capsys, monkeypatch):
    """A 100000 x 100000 shape took all memory until the kernel killed the process: the spec is
    refused before the grid is compiled."""
    def compile_grid(*args, **kwargs):
        raise AssertionError("compiled the 10^10-cell grid")

    monkeypatch.setattr(importlib.import_module("secplan.models.model"), "compile_grid", compile_grid)
    code, out, err = _run(capsys, "solve", _spec(tmp_path, 100000, 100000))
    assert code == 2 and "grid.shape" in err and "cells" in err and out == ""


def test_large_product_is_refused_before_it_is_built_with_the_way_to_raise_the_limit(tmp_path, capsys):
    spec = _spec(tmp_path, 120, 120)  # 302,400 game states: fine; the product is checked next
    code, out, err = _run(capsys, "solve", spec, "--formula", "GF g & (F G g | G F !g)", "--max-states", "300000")
    assert code == 2 and out == ""
    assert "--max-states" in err and "may have up to" in err and "GB" in err


def test_max_states_limits_and_raises(tmp_path, capsys):
    spec = _spec(tmp_path, 2, 3)
    code, _, err = _run(capsys, "solve", spec, "--max-states", "10")
    assert code == 2 and "--max-states" in err and "raise it with --max-states" in err
    assert _run(capsys, "solve", spec, "--max-states", "100000")[0] == 0
    code, _, err = _run(capsys, "solve", spec, "--max-states", "0")
    assert code == 2 and "--max-states 0" in err


def test_large_cell_matrix_goes_to_json_not_the_terminal(tmp_path, capsys):
    spec = _spec(tmp_path, 21, 21)
    code, out, _ = _run(capsys, "solve", spec)
    assert code == 0 and "21 x 21 values, not printed" in out and len(out) < 2000
    code, out, _ = _run(capsys, "solve", spec, "--json")
    assert code == 0 and len(json.loads(out)["cell_values"]) == 21


def test_small_cell_matrix_is_printed(tmp_path, capsys):
    code, out, _ = _run(capsys, "solve", _spec(tmp_path, 3, 4))
    assert code == 0 and "value from every cell (automaton in its initial state):" in out


def test_a_long_step_shows_progress_on_stderr(capsys):
    with phase("building the product", delay=0.0, interval=0.05):
        time.sleep(0.3)
    err = capsys.readouterr().err
    assert "building the product" in err


def test_a_quick_step_stays_quiet(capsys):
    with phase("quick", delay=5.0):
        pass
    assert "quick" not in capsys.readouterr().err


COUNTERS = "smg\n\nplayer robot m1, m2, m3, m4 endplayer\n\n" + "".join(
    f"module m{i}\n  x{i} : [0..99] init 0;\n  [] x{i}<99 -> 0.5:(x{i}'=x{i}+1) + 0.5:(x{i}'=x{i});\n"
    f"  [] x{i}=99 -> (x{i}'=0);\nendmodule\n\n" for i in range(1, 5)) + 'label "top" = x1=99;\n'


@pytest.mark.slow
@pytest.mark.requires_stormpy
def test_a_prism_model_too_large_to_build_is_refused_in_bounded_time_and_memory(tmp_path):
    """Four independent counters 0..99: 10^8 reachable states, which Storm alone would need about
    30 GB and several minutes to build (an audit run was killed by the OOM killer). With
    --max-states 1000000 the CLI exits 2 within 60 s and the process tree's peak RSS (the CLI and
    its size probe, os.wait4) stays under 2 GB."""
    model = tmp_path / "counters.smg"
    model.write_text(COUNTERS)
    err_path = tmp_path / "stderr.txt"
    with open(err_path, "w") as err_file:
        proc = subprocess.Popen([sys.executable, "-m", "secplan.reports.cli", "solve", str(model), "--formula", "F top",
                                 "--max-states", "1000000"], stdout=subprocess.DEVNULL, stderr=err_file,
                                env=dict(os.environ, MPLBACKEND="Agg"))
        timer = threading.Timer(60, proc.kill)
        timer.start()
        try:
            _, status, usage = os.wait4(proc.pid, 0)
        finally:
            timer.cancel()
    proc.returncode = os.waitstatus_to_exitcode(status)  # reaped here; keep Popen from waiting again
    err = err_path.read_text()
    assert proc.returncode == 2, f"exit {proc.returncode} (-9: still running after 60 s)\n{err}"
    assert "counters.smg: refused under --max-states 1000000: Storm's build ran out of its memory budget" in err
    assert "probably has more than 1,000,000 states (its variables allow up to 100,000,000;" in err
    assert "Traceback" not in err
    assert usage.ru_maxrss * 1024 < 2e9  # KiB on Linux
