#!/usr/bin/env bash
# The wrapper's cost per mj_step in instructions, which machine noise cannot change: counts the
# instructions of the direct FFI loop and of the wrapper loop under valgrind for two step counts,
# and reports the per-step difference (the second count minus the first cancels model loading).
source "$(dirname "$0")/callgrind-bench.sh"
echo "| scene | direct, instructions per step | wrapper, instructions per step | wrapper / direct (speed) |"
echo "|---|---|---|---|"
for scene in "mjcf/arm.xml 200 1200" "mjcf/clutter.xml 20 120"; do
  set -- $scene
  d=$(( ($(count direct "$1" "$3") - $(count direct "$1" "$2")) / ($3 - $2) ))
  w=$(( ($(count wrapper "$1" "$3") - $(count wrapper "$1" "$2")) / ($3 - $2) ))
  echo "| $1 | $d | $w | $(python3 -c "print(f'{$d / $w:.4f}')") |"
done
