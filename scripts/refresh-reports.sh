#!/bin/bash
# Regenerates the committed reports that README.md, BENCHMARKS.md and docs/ quote, at the code
# as it is checked out:
#   chains  the oracle method's chains, 100 cross-configuration episodes of each HAB task, in
#           docs/evaluation/oracle/ (table, endings, JSON, plot)
#   skills  every skill config's oracle from seeds 0-99, in docs/evaluation/oracle/skills.md
# Usage: scripts/refresh-reports.sh [chains] [skills]   (both without arguments)
# About an hour on 2 cores, most of it the chains; the release build first.
set -euo pipefail
cd "$(dirname "$0")/.."
parts=("$@")
[ ${#parts[@]} -eq 0 ] && parts=(chains skills)
cargo build --release --bin evaluate-task --bin run-oracle
for part in "${parts[@]}"; do
  case "$part" in
    chains)
      for task in tidy-house prepare-groceries set-table; do
        target/release/evaluate-task --task "$task" --episodes 100 --out docs/evaluation/oracle
      done
      ;;
    skills)
      summaries=$(mktemp)
      for config in configs/skills/*.toml; do
        target/release/run-oracle "$config" --runs 100 | tail -n 1 >> "$summaries"
      done
      python3 scripts/oracle-table.py "$(git rev-parse --short HEAD)" < "$summaries" > docs/evaluation/oracle/skills.md.tmp
      mv docs/evaluation/oracle/skills.md.tmp docs/evaluation/oracle/skills.md
      rm -f "$summaries"
      ;;
    *)
      echo "unknown part '$part': chains or skills" >&2
      exit 2
      ;;
  esac
done
