#!/usr/bin/env bash
# The project's everyday commands, on a fresh machine or not:
#
#   ./x sim-host COMMAND ...  any sim-host command: cargo run --release -p sim-host -- COMMAND ...
#   ./x reproduce [OPTIONS]   the paper's experiment, short for ./x sim-host reproduce
#   ./x test [ARGS]           every test, the firmware in QEMU included: cargo test --workspace
#   ./x setup                 only install what the commands above need
#
# Before running cargo it installs what is missing, and nothing else:
# - the Rust toolchain that rust-toolchain.toml pins, with its thumbv7em-none-eabihf
#   target, through `rustup toolchain install --no-self-update`. It goes beside your other toolchains:
#   your default toolchain is never changed (rustup uses the pin inside this folder only);
# - for `test`, Debian's qemu-system-arm when it is missing and this runs as root (or
#   with password-less sudo); otherwise it says how to install it, and the firmware
#   tests skip, saying why.
set -euo pipefail
cd "$(dirname "$0")"

say() { printf 'x: %s\n' "$*" >&2; }

setup_toolchain() {
  command -v rustup >/dev/null || {
    say "rustup is not installed: see https://rustup.rs, then run ./x again"
    exit 1
  }
  local pinned
  pinned=$(sed -n 's/^channel *= *"\(.*\)"/\1/p' rust-toolchain.toml)
  if ! rustup run "$pinned" rustc --print sysroot >/dev/null 2>&1 ||
     [ ! -d "$(rustup run "$pinned" rustc --print sysroot)/lib/rustlib/thumbv7em-none-eabihf" ]; then
    say "installing the pinned toolchain $pinned with its thumbv7em-none-eabihf target (rustup toolchain install; your default stays as it is): about 670 MB on disk, under a minute here"
    # --no-self-update: installing a toolchain must not update the user's rustup itself.
    rustup toolchain install --no-self-update || {
      say "could not install the pinned toolchain $pinned (rustup's message is above): check the network to static.rust-lang.org, then run ./x again"
      exit 1
    }
  fi
}

setup_qemu() {
  command -v qemu-system-arm >/dev/null && return 0
  local sudo=()
  if [ "$(id -u)" -ne 0 ]; then
    if command -v sudo >/dev/null && sudo -n true 2>/dev/null; then sudo=(sudo); else
      say "qemu-system-arm is missing and this is not root: the firmware tests will skip."
      say "install it with: sudo apt-get install qemu-system-arm"
      return 0
    fi
  fi
  if ! command -v apt-get >/dev/null; then
    say "qemu-system-arm is missing and there is no apt-get: install QEMU's ARM system emulator (qemu-system-arm) with your package manager; the firmware tests skip until then"
    return 0
  fi
  say "installing qemu-system-arm (Debian's package: 9 MB to download, about 43 MB installed, with the packages it needs; about a minute)"
  local status=0
  "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive apt-get update -qq || status=$?
  if [ "$status" -eq 0 ]; then
    "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive \
      apt-get install -y -qq --no-install-recommends qemu-system-arm >/dev/null || status=$?
  fi
  # On failure stop here: going on would only end in the firmware tests' vaguer error.
  if [ "$status" -ne 0 ]; then
    say "could not install qemu-system-arm: apt-get failed (exit $status; its message is above)."
  elif ! command -v qemu-system-arm >/dev/null; then
    say "could not install qemu-system-arm: apt-get succeeded but qemu-system-arm is not on PATH."
  fi
  if ! command -v qemu-system-arm >/dev/null; then
    say "the firmware tests need it: install qemu-system-arm by hand (or fix apt's sources), then run ./x again"
    exit 1
  fi
}

# Before a first build, what it will take (measured on this project's 2-core machines).
say_first_build() {
  local target=${CARGO_TARGET_DIR:-target}
  case "$1" in
    release) [ -e "$target/release/sim-host" ] ||
      say "first build of sim-host (release): about 150 CPU-seconds, 1.5 min on 2 idle cores, 0.6 GB in $target/" ;;
    test) [ -d "$target/debug/deps" ] ||
      say "first build of every test: about 3 min on 2 idle cores, then the tests run (about 3.5 min); about 3.6 GB in $target/" ;;
  esac
}

command=${1:-}
[ $# -gt 0 ] && shift
case "$command" in
  sim-host)
    setup_toolchain
    say_first_build release
    exec cargo run --release -p sim-host -- "$@"
    ;;
  reproduce)
    setup_toolchain
    say_first_build release
    exec cargo run --release -p sim-host -- reproduce "$@"
    ;;
  test)
    setup_toolchain
    setup_qemu
    say_first_build test
    exec cargo test --workspace "$@"
    ;;
  setup)
    setup_toolchain
    setup_qemu
    ;;
  *)
    sed -n '2,/^set /{/^#/s/^# \{0,1\}//p}' "$0" >&2
    exit 2
    ;;
esac
