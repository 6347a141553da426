#!/bin/sh
# The cases of the SocketCAN step, run inside the guest by /init on vcan0
# (scripts/socketcan_vm.sh). Every case prints its output between
#   SBW-OUT-BEGIN <case>   and   SBW-OUT-END <case> rc=<n>
# and files come back base64-encoded (gzip) between
#   SBW-FILE-BEGIN <name>  and   SBW-FILE-END <name>
# The host (scripts/vm/check_guest.py) judges every case from these; this
# script's own status is that of the vcan_tests binary and of every `sbw`
# process that should have exited 0.
rc=0
IF=vcan0

# The guest is software-emulated: periods take up to ~20 ms where they
# should take 1. These limits let the loop ride that out; the run reports
# every missed deadline, so the widening is visible (never gated on). The
# status limit is the widest: under load the loop's first period comes up
# to 1.5 s after bring-up (the runtime locks memory and raises its
# priority only then), and the status age counts from bring-up.
SLOW="--answer-timeout-ms 1000 --status-timeout-ms 3000 --feedback-timeout-periods 100 --sensor-timeout-periods 100 --max-rate 500"
WHEEL_SLOW="--watchdog-ms 1000"

stat() { cat /sys/class/net/$IF/statistics/tx_packets; }

put_file() { # name path
  echo "SBW-FILE-BEGIN $1"
  gzip -c "$2" | base64
  echo "SBW-FILE-END $1"
}

# pair CASE MOTOR CONTROLLER WHEEL_DELAY DURATION [sbw run args...]
# sbw virtual-wheel in one process, sbw run in another; WHEEL_DELAY > 0
# starts the wheel that many seconds after the host (a drive still
# booting). Extra commands for the middle of the run come from $DURING,
# run in the background $DURING_AT seconds after the host reported its
# drive up ("… up in N ms"): a fixed time after the host process started
# was not enough, as the host's start (the preflight analysis) takes
# 0.1-1 s in the slow guest, and an injected frame then came before the
# host's socket was open or during bring-up. The wait is bounded (20 s);
# a frame it sends late shows in the checks as the missing reaction.
pair() {
  name=$1 motor=$2 ctrl=$3 delay=$4 dur=$5
  shift 5
  echo "SBW-OUT-BEGIN $name"
  f0=$(stat)
  t0=$(date +%s)
  if [ "$delay" = 0 ]; then
    sbw virtual-wheel --bus socketcan:$IF --motor "$motor" --duration $((dur + 8)) $WHEEL_SLOW > /tmp/wheel.out 2>&1 &
    wheel=$!
    sleep 0.5
  fi
  rm -f /tmp/host.out
  if [ -n "$DURING" ]; then
    (i=0
     while ! grep -q " up in " /tmp/host.out 2>/dev/null && [ $i -lt 200 ]; do sleep 0.1; i=$((i + 1)); done
     [ $i -lt 200 ] || echo "the host did not report its drive up within 20 s; sending anyway"
     sleep "${DURING_AT:-1.5}"; eval "$DURING") > /tmp/during.out 2>&1 &
    during=$!
  fi
  if [ "$delay" != 0 ]; then
    (sleep "$delay"; exec sbw virtual-wheel --bus socketcan:$IF --motor "$motor" --duration $((dur + 8)) $WHEEL_SLOW) > /tmp/wheel.out 2>&1 &
    wheel=$!
  fi
  # To a file (for the wait above), printed when the run ends.
  sbw run --bus socketcan:$IF --motor "$motor" --controller "$ctrl" --duration "$dur" $SLOW "$@" > /tmp/host.out 2>&1
  r=$?
  cat /tmp/host.out
  [ -n "$DURING" ] && wait $during && sed 's/^/during: /' /tmp/during.out
  kill $wheel 2>/dev/null
  wait $wheel 2>/dev/null
  sed 's/^/wheel: /' /tmp/wheel.out
  echo "bus: $(( $(stat) - f0 )) frames on $IF in $(( $(date +%s) - t0 )) s"
  echo "SBW-OUT-END $name rc=$r"
  [ "$r" -eq 0 ] || rc=1
}

echo "SBW-OUT-BEGIN vcan_tests"
vcan_tests --test-threads=1 2>&1
r=$?
echo "SBW-OUT-END vcan_tests rc=$r"
[ "$r" -eq 0 ] || rc=1

# Both drives, every controller: bring-up, steady state, stop.
DURING=
for motor in sensowheel odrive; do
  for ctrl in open torque position; do
    pair "run-$motor-$ctrl" $motor $ctrl 0 2
  done
  # The drive starts 1 s after the host: bring-up retries until it answers.
  pair "late-$motor" $motor torque 1 2
done

# Interop: can-utils' candump records the run; the host decodes it with
# cantools and compares with the MCAP log.
for motor in sensowheel odrive; do
  candump -L $IF > /tmp/$motor.candump.log &
  dump=$!
  pair "interop-$motor" $motor torque 0 2 --out /tmp/$motor.mcap --candump /tmp/$motor.sbw.log
  kill $dump; wait $dump 2>/dev/null
  echo "SBW-OUT-BEGIN replay-$motor"
  node=
  [ "$motor" = odrive ] && node="--node-id 1"
  sbw replay --motor $motor $node /tmp/$motor.candump.log 2>&1
  r=$?
  echo "SBW-OUT-END replay-$motor rc=$r"
  [ "$r" -eq 0 ] || rc=1
  put_file $motor.candump.log /tmp/$motor.candump.log
  put_file $motor.mcap /tmp/$motor.mcap
done

# Injected frames (cansend), under the open-loop controller (the one
# least upset by the guest's stalls, which can destabilise a closed loop
# and trip the supervisor before the frame comes), one run each where the frame is on the
# control path (its fault latches), one run for those that are not.
inject() { # case motor frames...
  name=$1 motor=$2
  shift 2
  DURING=""
  for fr in "$@"; do DURING="$DURING cansend $IF $fr;"; done
  # 0.3 s after the host reported its drive up: the loop runs.
  DURING_AT=0.3
  pair "inject-$name" $motor open 0 2
  DURING= DURING_AT=
}
# Frames for nobody, on an ODrive run (0x212: a SENSO-Wheel id no drive
# here uses; the ODrive is node 1, ids 0x020..0x03F).
inject unknown-ids odrive 123#DEADBEEF 7FF# 12345678#00 555#0102030405060708 212#00
inject wrong-dlc-211 sensowheel 211#0102
inject wrong-dlc-0f0 odrive 0F0#01
inject e2e-crc odrive 0F0#00050000
# A sensor frame with the counter nibble set to 15 (never sent) and the
# CRC of byte 0 left as the sender computed it for another counter.
inject e2e-counter odrive 0F0#A50F1000
# A stale feedback frame with a position the wheel is nowhere near:
# 90000 degrees (10^7 increments of 0.009°, 1571 rad, 250 turns): an
# implausible step for any stall of the slow guest under 3 s at
# --max-rate 500. (720° was plausible after a 25 ms stall.) The wheel's
# own answer usually follows it within the host's period: every feedback
# frame is checked as it arrives (Supervisor::feedback_frame).
inject stale-211 sensowheel 211#8096980000000000

# The flood: cangen as fast as it can (no gap) on an id nobody uses, for
# the whole run. The loop reads at most 64 frames a period.
for motor in odrive sensowheel; do
  DURING="timeout 2 cangen $IF -g 0 -I 555 -L 8 -p 1"
  DURING_AT=0.5
  pair flood-$motor $motor open 0 3
done
DURING= DURING_AT=

exit $rc
