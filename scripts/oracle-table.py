#!/usr/bin/env python3
"""The skill oracles' table, from run-oracle's summary lines on stdin (one per skill config).

    run-oracle CONFIG --runs 100 | tail -n 1  (for each config) | python3 scripts/oracle-table.py COMMIT
"""

import re
import sys

LINE = re.compile(r"^(?P<config>\S+): oracle succeeded in (?P<ok>\d+)/(?P<runs>\d+) runs \(\d+%\), (?P<steps>\d+) steps on average; endings: (?P<endings>.*)$")


def main():
    commit = sys.argv[1] if len(sys.argv) > 1 else "?"
    print("# The skill oracles\n")
    print(f"`scripts/refresh-reports.sh skills` at {commit}: each skill config's oracle from seeds 0-99")
    print("(`run-oracle CONFIG --runs 100`), with the paper's start noise.\n")
    print("| config | success | mean steps | the other endings |")
    print("|---|---|---|---|")
    for line in sys.stdin:
        match = LINE.match(line.strip())
        if not match:
            sys.exit(f"not a run-oracle summary line: {line.strip()!r}")
        name = match["config"].rsplit("/", 1)[-1].removesuffix(".toml")
        others = [e for e in match["endings"].split(", ") if not e.startswith("success ")]
        print(f"| `{name}` | {match['ok']}/{match['runs']} | {match['steps']} | {', '.join(others) or '—'} |")


if __name__ == "__main__":
    main()
