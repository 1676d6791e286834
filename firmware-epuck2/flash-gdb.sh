#!/bin/sh
# Flashes an ELF through the e-puck2's on-board programmer, a Black Magic Probe-style
# GDB server on the robot's USB: the cargo runner (`cargo run --release`).
#
# The sequence is GCtronic's (Project_template/Debug_project_template.launch in
# e-puck2/e-puck2_main-processor: `target extended-remote <port>`, `monitor
# swdp_scan`, `attach 1`, then load), with the programmer switched to the F407 first,
# a check of every section against flash after the load, and `kill`, which resets the
# robot into the new firmware.
#
# Selecting the F407: the programmer keeps its serial mode in its own flash
# (`findLastModeWrittenToFlash`, src/communications.c, e-puck2/e-puck2-programmer) and,
# when none was ever written, starts in DEFAULT_COMM_MODE = UART_ESP_PASSTHROUGH
# (src/communications.h): mode 2, "Programming/serial monitor of the ESP and GDB over
# USB", where the second port carries the ESP32's UART and the second GDB interface is
# off (`platform_is_second_gdb_interface_active`, src/platform.c). `monitor select_mode
# 1` (cmd_select_mode, src/platform_commands.h) switches to UART_407_PASSTHROUGH, "Serial
# monitor of the main processor and GDB over USB and Bluetooth", and stores it in the
# programmer's flash, so the F407's logs reach the second port from then on.
#
# Failure: GDB in batch mode carries on after a failed command and exits 0, so every
# step is echoed as `step=NAME` and checked from GDB's output (`check_log` below): a
# step without its success line, or with one of GDB's or the probe's failure messages,
# makes this script exit 1 and name the step.
#
#   flash-gdb.sh --self-test   checks `check_log` on canned GDB outputs (CI runs it)
#
#   EPUCK2_GDB_PORT   the GDB server's serial port (default /dev/ttyACM0: the first
#                     of the programmer's two ports on Linux; macOS: /dev/cu.usbmodem…1;
#                     Windows: COMn, the lower-numbered "GDB Server" port)
#   EPUCK2_GDB        the GDB to use (default: gdb-multiarch, else arm-none-eabi-gdb)
set -eu

# check_log FILE: exit status 0 if every step of the GDB run in FILE succeeded, else
# prints the first failed step to stderr and returns 1.
step_text() { # FILE STEP: the lines GDB printed for STEP
  awk -v want="step=$2" '/^step=/ { on = ($0 == want); next } on { print }' "$1"
}
check_step() { # FILE STEP SUCCESS_REGEX FAILURE_REGEX
  if ! grep -qx "step=$2" "$1"; then
    echo "flash-gdb.sh: step $2 did not run (an earlier step stopped GDB)" >&2; return 1
  fi
  text=$(step_text "$1" "$2")
  if printf '%s\n' "$text" | grep -Eqi "$4"; then
    echo "flash-gdb.sh: step $2 failed: $(printf '%s\n' "$text" | grep -Ei "$4" | head -n 1)" >&2
    return 1
  fi
  if ! printf '%s\n' "$text" | grep -Eq "$3"; then
    echo "flash-gdb.sh: step $2 failed: no line matching '$3'" >&2; return 1
  fi
}
check_log() {
  common='error|failed|fail|not recognized|undefined command|no such file|timed out|closed|refused|not supported'
  check_step "$1" connect 'Remote debugging using' "$common" &&
  check_step "$1" select_f407 'Switched to mode 1' "$common" &&
  check_step "$1" scan 'STM32F4|Available Targets' "$common|no targets" &&
  check_step "$1" attach 'Attaching to' "$common|don't have|unable" &&
  check_step "$1" load 'Transfer rate' "$common|load failed" &&
  check_step "$1" verify 'matched' "$common|MIS-MATCHED|mismatch" &&
  check_step "$1" reset '' 'error|failed' &&
  grep -qx 'step=done' "$1"
}

if [ "${1:-}" = "--self-test" ]; then
  dir=$(mktemp -d "${TMPDIR:-/tmp}/flash-gdb-test.XXXXXX")
  trap 'rm -rf "$dir"' EXIT
  good="$dir/good"
  cat >"$good" <<'LOG'
step=connect
Remote debugging using /dev/ttyACM0
step=select_f407
Switched to mode 1 : UART_407_PASSTHROUGH
step=scan
Target voltage: ABSENT!
Available Targets:
No. Att Driver
 1      STM32F40x M4
step=attach
Attaching to program: firmware-epuck2, Remote target
0x08000f3a in ?? ()
step=load
Loading section .vector_table, size 0x188 lma 0x8000000
Loading section .text, size 0x11460 lma 0x8000188
Start address 0x08000188, load size 77520
Transfer rate: 21 KB/sec, 928 bytes/write.
step=verify
Section .vector_table, range 0x8000000 -- 0x8000188: matched.
Section .text, range 0x8000188 -- 0x80115e8: matched.
step=reset
[Inferior 1 (Remote target) killed]
step=done
LOG
  check_log "$good" || { echo "self-test: a good run was refused" >&2; exit 1; }
  # Each bad run: the good log with one step's lines replaced; each must be refused.
  bad() { # NAME SED_SCRIPT
    sed "$2" "$good" >"$dir/$1"
    if check_log "$dir/$1" 2>/dev/null; then
      echo "self-test: a run with a failed $1 was accepted" >&2; exit 1
    fi
  }
  bad connect 's|^Remote debugging using .*|/dev/ttyACM0: No such file or directory.|'
  bad select_f407 's|^Switched to mode 1.*|"monitor" command not supported by this target.|'
  bad scan 's|^ 1      STM32F40x M4|SW-DP scan failed!|; /^Available Targets/d'
  bad attach 's|^Attaching to program.*|Attaching to Remote target failed|'
  bad load 's|^Transfer rate.*|Load failed|'
  bad verify '0,/: matched\.$/s|: matched\.$|: MIS-MATCHED!|'
  bad stopped '/^step=verify$/,$d'
  echo "flash-gdb.sh self-test: ok (1 good run accepted, 7 failed runs refused)"
  exit 0
fi

elf=${1:?usage: flash-gdb.sh ELF | flash-gdb.sh --self-test}
port=${EPUCK2_GDB_PORT:-/dev/ttyACM0}
gdb=${EPUCK2_GDB:-}
if [ -z "$gdb" ]; then
  for candidate in gdb-multiarch arm-none-eabi-gdb; do
    if command -v "$candidate" >/dev/null 2>&1; then gdb=$candidate; break; fi
  done
fi
if [ -z "$gdb" ]; then
  echo "flash-gdb.sh: no ARM-capable GDB found: install gdb-multiarch (Debian/Ubuntu)" \
    "or arm-none-eabi-gdb, or set EPUCK2_GDB" >&2
  exit 1
fi
if [ ! -e "$port" ]; then
  echo "flash-gdb.sh: $port does not exist: is the robot on and its USB plugged in?" \
    "Set EPUCK2_GDB_PORT to the programmer's GDB port." >&2
  exit 1
fi
log=$(mktemp "${TMPDIR:-/tmp}/flash-gdb.XXXXXX")
trap 'rm -f "$log"' EXIT
status=0
"$gdb" -nx --batch \
  -ex "set pagination off" \
  -ex "set confirm off" \
  -ex "echo step=connect\n" \
  -ex "target extended-remote $port" \
  -ex "echo step=select_f407\n" \
  -ex "monitor select_mode 1" \
  -ex "echo step=scan\n" \
  -ex "monitor swdp_scan" \
  -ex "echo step=attach\n" \
  -ex "attach 1" \
  -ex "echo step=load\n" \
  -ex "load" \
  -ex "echo step=verify\n" \
  -ex "compare-sections" \
  -ex "echo step=reset\n" \
  -ex "kill" \
  -ex "echo step=done\n" \
  "$elf" >"$log" 2>&1 || status=$?
cat "$log"
if [ "$status" -ne 0 ]; then
  echo "flash-gdb.sh: $gdb exited with status $status" >&2
  exit 1
fi
check_log "$log" || exit 1
echo "flash-gdb.sh: flashed, verified and reset"
