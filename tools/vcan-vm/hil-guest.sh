#!/bin/sh
# HIL runs inside the vcan VM (busybox sh; started by run-vcan-vm.sh --script, with --share).
#
# Every directory /share/jobs/NAME/ is one run, given as the command lines of its three
# processes, one argument per line: canlog.argv, plant.argv, firmware.argv (written on the host
# from the command lines tools/hil itself starts; the run folder in them is /tmp/runs/NAME). The
# processes are started the way tools/hil_lib/supervise.py starts them: the bus logger until it
# has joined the bus (its ready file), then the plant until its first progress line, then the
# firmware; when both have ended the logger gets SIGTERM. can-utils' candump -L records the same
# traffic next to it (started first, stopped last) into vcan0.candump.log.
#
# Afterwards /share/jobs/NAME/out/ holds the run folder, plus
#   guest-processes.txt  one line per process: NAME EXIT_STATUS WALL_S
#   .NAME.argv-run       the command line as it was run, one argument per line
# The script exits 0 when every process of every run exited 0 (the host checks the rest).
# Limits: RUN_TIMEOUT_S (default 90) for plant and firmware of one run.
# Under emulation starting a process costs tens of milliseconds: the waits and the clock use
# shell builtins only.
set -u
IFACE=vcan0
timeout_s=${RUN_TIMEOUT_S:-90}

# cs: the guest's uptime in centiseconds (builtins only)
uptime_cs() {
  read -r _up _ </proc/uptime
  cs=${_up%.*}${_up#*.}
  cs=${cs#"${cs%%[!0]*}"}
  cs=${cs:-0}
}
# secs CS: CS centiseconds as seconds with two decimals
secs() { printf '%d.%02d' $(($1 / 100)) $(($1 % 100)); }

# start NAME ARGV_FILE STDOUT STDERR: run the command line of ARGV_FILE in the background
start() {
  _name=$1
  _file=$2
  _o=$3
  _e=$4
  set --
  while IFS= read -r _a || [ -n "$_a" ]; do set -- "$@" "$_a"; done <"$_file"
  printf '%s\n' "$@" >"$out/.$_name.argv-run"
  uptime_cs
  "$@" </dev/null >"$_o" 2>"$_e" &
  eval "pid_$_name=\$! t0_$_name=$cs"
}

# finish NAME: wait for it and note its exit status and wall time
finish() {
  eval "_pid=\$pid_$1"
  wait "$_pid"
  _rc=$?
  eval "_t0=\$t0_$1"
  uptime_cs
  echo "$1 $_rc $(secs $((cs - _t0)))" >>"$out/guest-processes.txt"
  [ "$_rc" -eq 0 ] || status=1
  echo "hil-guest: $name: $1 exit status $_rc"
}

# wait_for SECONDS COMMAND...: poll COMMAND (a shell function or builtin) every 20 ms until it
# succeeds or SECONDS have passed
wait_for() {
  uptime_cs
  _end=$((cs + $1 * 100))
  shift
  while ! "$@"; do
    uptime_cs
    [ "$cs" -lt "$_end" ] || return 1
    sleep 0.02
  done
}

has_socket() {  # PID: the process has a socket open
  for _fd in /proc/"$1"/fd/*; do
    [ -S "$_fd" ] && return 0
  done
  return 1
}

has_progress() {  # FILE: its first line is a progress line
  _line=
  IFS= read -r _line <"$1" 2>/dev/null
  case "$_line" in progress\ *) return 0 ;; esac
  return 1
}

status=0
[ -d /share/jobs ] || { echo "hil-guest: /share/jobs is missing"; exit 2; }
ip -d link show "$IFACE" | head -n 3
for job in /share/jobs/*/; do
  name=$(basename "$job")
  out=/tmp/runs/$name
  rm -rf "$out"
  mkdir -p "$out"
  : >"$out/guest-processes.txt"
  uptime_cs
  t_run=$cs
  echo "hil-guest: $name: starting at $(secs "$t_run") s"

  candump -L -d -r 8388608 "$IFACE" </dev/null >"$out/$IFACE.candump.log" 2>"$out/candump.log" &
  pid_candump=$!
  t0_candump=$t_run
  wait_for 10 has_socket "$pid_candump" || echo "hil-guest: $name: candump did not open its socket"
  sleep 0.2  # from socket() to bind(): a moment

  start canlog "$job/canlog.argv" /dev/null "$out/canlog.log"
  wait_for 10 test -e "$out/.canlog-ready" || echo "hil-guest: $name: canlog did not get ready"
  start plant "$job/plant.argv" "$out/plant.progress" "$out/plant.log"
  wait_for 10 has_progress "$out/plant.progress" ||
    echo "hil-guest: $name: no progress line from the plant"
  start firmware "$job/firmware.argv" /dev/null "$out/firmware.log"

  # bounded wait for plant and firmware
  (
    sleep "$timeout_s"
    echo "hil-guest: $name: still running after $timeout_s s, stopping it"
    kill -TERM "$pid_firmware" "$pid_plant" 2>/dev/null
    sleep 3
    kill -KILL "$pid_firmware" "$pid_plant" 2>/dev/null
  ) &
  pid_guard=$!
  finish plant
  finish firmware
  kill "$pid_guard" 2>/dev/null

  sleep 0.2  # the last frames reach the loggers
  kill -TERM "$pid_canlog" 2>/dev/null
  finish canlog
  kill -TERM "$pid_candump" 2>/dev/null
  finish candump
  uptime_cs
  echo "hil-guest: $name: done in $(secs $((cs - t_run))) s;" \
    "frames: canlog $(wc -l <"$out/bus.candump.log" 2>/dev/null || echo -),"\
    "candump $(wc -l <"$out/$IFACE.candump.log")"
  tail -n 3 "$out/plant.log" "$out/firmware.log" "$out/canlog.log" "$out/candump.log" 2>/dev/null

  rm -rf "$job/out"
  cp -a "$out" "$job/out" || { echo "hil-guest: $name: copying the run folder failed"; status=1; }
done
exit $status
