# Sourced by the instruction-count benches (bench-overhead.sh, bench-forward.sh): builds the
# physics bench and defines `count LOOP SCENE CALLS`, the instructions of one of its loops under
# callgrind (deterministic, which machine noise cannot change).
set -euo pipefail
cd "$(dirname "$0")/.."
command -v valgrind >/dev/null || { echo "needs valgrind: apt-get install -y valgrind"; exit 1; }
bench=$(cargo bench --bench physics --no-run --message-format=json 2>/dev/null \
  | grep -o '"executable":"[^"]*physics[^"]*"' | tail -1 | cut -d'"' -f4)
count() { # loop scene calls -> instructions
  valgrind --tool=callgrind --callgrind-out-file=/dev/null "$bench" loop "$1" "$2" "$3" 2>&1 \
    | sed -n 's/.*Collected : *\([0-9]*\).*/\1/p'
}
