#!/usr/bin/env python3
"""The recipe comparison's table: one row per run under checkpoints/recipe/ARM/SKILL/seedN.

For each run: the final held-out success (summary.json: 100 starts of the skill config's own
split), the periodic held-out evaluations (32 starts each), the training episodes' success and
the policy's entropy over the last 20 updates, and how the training episodes of the last 50
updates ended (log.csv's ended_* columns, weighted by the episodes of each update).

    python3 scripts/recipe-table.py [ROOT]
"""

import csv
import json
import sys
from pathlib import Path

ENDINGS = ["success", "time_limit", "force", "wrong_object", "dropped", "region_left", "stopped_away", "other"]


def number(text):
    return float(text) if text not in ("", None) else None


def row(run):
    """The run's row, or None before its first update."""
    log = list(csv.DictReader(open(run / "log.csv")))
    if not log:
        return None
    summary = json.load(open(run / "summary.json")) if (run / "summary.json").exists() else None
    final = summary["final_evaluation"] if summary and summary.get("final_evaluation") else None
    evals = [(int(number(r["env_steps"])), number(r["eval_success_rate"])) for r in log if number(r.get("eval_success_rate")) is not None]
    last = log[-20:]
    success = sum(number(r["success_rate"]) or 0.0 for r in last) / len(last)
    entropy = sum(number(r["entropy"]) for r in last) / len(last)
    tail = log[-50:]
    episodes = sum(number(r["episodes"]) for r in tail)
    endings = {}
    for name in ENDINGS:
        key = f"ended_{name}"
        if key in tail[0]:
            endings[name] = sum((number(r[key]) or 0.0) * number(r["episodes"]) for r in tail) / max(episodes, 1.0)
    arm, skill, seed = run.parts[-3], run.parts[-2], run.parts[-1]
    steps = int(number(log[-1]["env_steps"]))
    curve = ", ".join(f"{100 * s:.0f}" for _, s in evals)
    final_text = f"**{100 * final['success_rate']:.0f}%**" if final else f"(running, {steps / 1e6:.2f}M)"
    ended = ", ".join(f"{name.replace('_', ' ')} {100 * share:.0f}" for name, share in endings.items() if share >= 0.005 and name != "success")
    return f"| {skill} | {arm} | {seed[4:]} | {steps / 1e6:.2f}M | {final_text} | {curve} | {100 * success:.0f}% | {entropy:.2f} | {ended} |"


def main():
    root = Path(sys.argv[1] if len(sys.argv) > 1 else "checkpoints/recipe")
    runs = sorted(p.parent for p in root.glob("*/*/seed*/log.csv"))
    runs.sort(key=lambda r: (r.parts[-2], r.parts[-3], r.parts[-1]))
    print("| skill | arm | seed | steps | final held-out success (100) | periodic held-out success, % (32 each) | training success, last 20 updates | entropy, last 20 | how the last 50 updates' other episodes ended, % |")
    print("|---|---|---|---|---|---|---|---|---|")
    for line in filter(None, map(row, runs)):
        print(line)


if __name__ == "__main__":
    main()
