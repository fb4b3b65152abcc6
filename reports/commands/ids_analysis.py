"""``secplan ids-analysis --window W --max-anomalies K --p P [--json]``: false alarms of a window IDS."""

from __future__ import annotations

import argparse
import math

from secplan.reports.commands._common import add_output, print_json
from secplan.verify.ltl.ids_analysis import analyse_window_ids

__all__ = ["add_arguments", "run"]


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--window", type=int, required=True, metavar="W", help="window length in steps")
    p.add_argument("--max-anomalies", type=int, required=True, metavar="K",
                   help="alarm when more than K anomalies fall in a window of W steps")
    p.add_argument("--p", type=float, required=True, metavar="P", help="anomaly probability per step")
    add_output(p)



def run(args: argparse.Namespace) -> int:
    """Print the per-window false-alarm probability and the expected steps to the first alarm.

    Bad W, K or p raise ``InputError`` (exit code 2 through the CLI).
    """
    r = analyse_window_ids(args.window, args.max_anomalies, args.p)
    steps = None if math.isinf(r.expected_steps_to_alarm) else r.expected_steps_to_alarm
    if args.json:
        print_json({
            "window": r.window, "max_anomalies": r.max_anomalies, "p": r.p,
            "false_alarm_probability": r.false_alarm_probability,
            "expected_steps_to_first_alarm": steps,
            "chain_states": r.chain_states, "status": r.status,
        })
        return 0
    print(f"window IDS: alarm when more than {r.max_anomalies} anomalies in {r.window} steps; "
          f"anomaly probability {r.p:g} per step, no attacker")
    print(f"false-alarm probability of one window: {r.false_alarm_probability:.4f}")
    if steps is None:
        print("expected steps before the first alarm: never (no alarm is possible)")
    else:
        print(f"expected steps before the first alarm: {steps:.2f} (Markov chain of {r.chain_states} states)")
    return 0
