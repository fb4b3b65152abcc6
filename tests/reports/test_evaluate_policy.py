"""``secplan evaluate --policy``: a learned Q-table's greedy policy gives the numbers of the same
run's strategy file; randomised policies; errors that name the observation."""

import json
import textwrap

import pytest

from secplan.reports.cli import build_parser
from secplan_testkit.cli import secplan
from secplan_testkit.data import data_file

SPEC = data_file("small_3x3.toml").read_text()


@pytest.fixture(scope="module")
def learned(tmp_path_factory):
    d = tmp_path_factory.mktemp("learned")
    spec = d / "small.toml"
    spec.write_text(SPEC)
    run = d / "run"
    r = secplan("learn", str(spec), "--episodes", "3000", "--steps", "64", "--seed", "3", "--checkpoints", "1",
                "--out", str(run))
    assert r.returncode == 0, r.stderr
    return spec, run


def test_greedy_policy_of_the_q_table_equals_the_strategy_file(learned, tmp_path):
    spec, run = learned
    policy = tmp_path / "qtable.py"
    policy.write_text(textwrap.dedent(f"""\
        import json
        import numpy as np
        from secplan.verify.problem.problem import load_problem
        from secplan.learning.envs import ObservationLayout

        VALUES = np.load({str(run / "checkpoint.npz")!r}, allow_pickle=False)["values"]
        PAIR = json.load(open({str(run / "manifest.json")!r}))["extra"]["rabin_pair"]
        PROBLEM = load_problem({str(spec)!r})
        LAYOUT = ObservationLayout.of(PROBLEM)
        GAME = PROBLEM.model.game

        def greedy(obs):
            s, q = PROBLEM.product.index.decode(LAYOUT.state_of(obs, 0))
            row = VALUES[PAIR, q, GAME.row_start[s]:GAME.row_start[s + 1]]
            return int(np.argmax(row))          # first maximum, as the learner breaks ties
        """))
    by_policy = secplan("evaluate", str(spec), "--policy", f"{policy}:greedy", "--json")
    by_file = secplan("evaluate", str(spec), "--strategy", str(run), "--json")
    assert by_policy.returncode == 0, by_policy.stderr
    assert by_file.returncode == 0, by_file.stderr
    a, b = json.loads(by_policy.stdout), json.loads(by_file.stdout)
    assert a["randomised"] is False and a["queries"] > 0 and a["attacker"] == "best response"
    assert a["value"] == b["value"] and a["lower"] == b["lower"] and a["game_value"] == b["game_value"]
    assert a["exact"] is b["exact"] is True and a["optimality_gap"] == b["optimality_gap"]
    assert a["cell_values"] == b["cell_values"]
    cells = [v for row in a["cell_values"] for v in row if v is not None]
    assert max(cells) - min(cells) > 0.5  # a comparison of real numbers, not of zeros


def test_randomised_policy_through_the_cli(tmp_path):
    policy = tmp_path / "coin.py"
    policy.write_text(textwrap.dedent("""\
        import numpy as np

        def coin(obs):                 # state 0: north 0.2, south 0.3, wait 0.5
            return np.array([0.2, 0.3, 0.5]) if obs[0] == 0 else 0
        """))
    r = secplan("evaluate", "examples/robot_intruder.smg", "--formula", 'F "goal"', "--policy", f"{policy}:coin", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["randomised"] is True and out["cell_values"] is None
    assert out["value"] == pytest.approx(0.75 * 0.2 / 0.5, abs=1e-9)  # waiting retries
    assert out["exact"] is True and out["game_value"] == pytest.approx(0.75)
    assert out["optimality_gap"] == pytest.approx(0.75 - 0.3, abs=1e-9) and out["is_optimal"] is False
    assert out["equilibrium"] is False


def test_module_policy_from_the_current_directory(tmp_path):
    (tmp_path / "northpolicy.py").write_text("def north(obs):\n    return 0\n")
    spec = tmp_path / "small.toml"
    spec.write_text(SPEC)
    r = secplan("evaluate", str(spec), "--policy", "northpolicy:north", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "policy: northpolicy:north (deterministic, queried at" in r.stdout


def test_loading_a_module_policy_leaves_sys_path_as_it_was(tmp_path, monkeypatch):
    """Regression: the working directory was left on sys.path for good after a MODULE:CALLABLE
    policy was imported in-process (so the repository folders became importable top-level names)."""
    import sys

    from secplan.reports.commands.evaluate import load_policy

    (tmp_path / "eastpolicy.py").write_text("def east(obs):\n    return 3\n")
    monkeypatch.chdir(tmp_path)
    monkeypatch.delitem(sys.modules, "eastpolicy", raising=False)
    before = list(sys.path)
    assert load_policy("eastpolicy:east")(None) == 3
    assert sys.path == before


@pytest.mark.parametrize("body, message", [
    ("return 9", "policy returned action 9 at observation [0, 0, 0] (cell (0, 0), automaton state 0); "
                 "legal actions: 0..3"),
    ("raise KeyError('x')", "policy raised KeyError: 'x' at observation [0, 0, 0] (cell (0, 0), automaton state 0)"),
    ("return np.array([0.5, 0.5, 0.5, 0.5])", "policy's probabilities sum to 2.0 at observation [0, 0, 0]"),
    ("return (0, None)", "policy returned a tuple at observation [0, 0, 0]"),
    ("return 'N'", "policy returned 'N'"),
])
def test_bad_policies_exit_2_naming_the_observation(tmp_path, body, message):
    policy = tmp_path / "bad.py"
    policy.write_text(f"import numpy as np\n\ndef bad(obs):\n    {body}\n")
    spec = tmp_path / "small.toml"
    spec.write_text(SPEC)
    r = secplan("evaluate", str(spec), "--policy", f"{policy}:bad")
    assert r.returncode == 2
    assert message in r.stderr and "Traceback" not in r.stderr


def test_policy_spec_errors_and_exclusive_options(tmp_path, capsys):
    for spec, message in (("nosuchmodule_xyz:f", "cannot import nosuchmodule_xyz"), ("math", "expected MODULE:CALLABLE"),
                          ("math:pi", "pi is not callable"), (f"{tmp_path}/missing.py:f", "no such file")):
        r = secplan("evaluate", "surveillance", "--policy", spec)
        assert r.returncode == 2 and message in r.stderr, r.stderr
    with pytest.raises(SystemExit) as exc:
        build_parser().parse_args(["evaluate", "surveillance", "--policy", "m:f", "--strategy", "d"])
    assert exc.value.code == 2
    assert "not allowed with argument" in capsys.readouterr().err
