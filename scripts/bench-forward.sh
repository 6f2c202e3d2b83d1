#!/usr/bin/env bash
# What a control step's physics costs, in instructions (which machine noise cannot change): per
# call of mj_step, mj_forward and the kinematics alone (mj_kinematics, mj_comPos, mj_camlight),
# from the difference of two call counts under valgrind. A control step (`EnvState::control_step`)
# makes 4 mj_step and 2 mj_forward calls; the last column is what it would cost with the two
# forwards cut to the kinematics, as a share of what it costs now.
source "$(dirname "$0")/callgrind-bench.sh"
per_call() { # loop scene few many -> instructions per call
  echo $(( ($(count "$1" "$2" "$4") - $(count "$1" "$2" "$3")) / ($4 - $3) ))
}
echo "| scene | mj_step | mj_forward | kinematics | control step now (4 steps + 2 forwards) | with the kinematics instead |"
echo "|---|---|---|---|---|---|"
for scene in "mjcf/clutter.xml 20 120" "apartment 20 120"; do
  set -- $scene
  s=$(per_call wrapper "$1" "$2" "$3")
  f=$(per_call forward "$1" "$2" "$3")
  k=$(per_call kinematics "$1" "$2" "$3")
  now=$(( 4 * s + 2 * f ))
  cut=$(( 4 * s + 2 * k ))
  echo "| $1 | $s | $f | $k | $now | $cut ($(python3 -c "print(f'{$cut / $now:.2f}')")×) |"
done
