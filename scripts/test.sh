#!/usr/bin/env bash
# Every test of sbw, from a fresh machine: Python venv, golden data, Rust
# formatting / lints / tests, the embedded build, the Python bindings and
# their scipy / python-control verification suite.
#
#   scripts/test.sh            # everything
#   SBW_VENV=/path scripts/test.sh   # reuse another venv location
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
root=$(pwd)
venv=${SBW_VENV:-$root/.venv}
py="$venv/bin/python"

step() { printf '\n==> %s\n' "$*"; }

step "Python venv at $venv"
if [ ! -x "$py" ]; then
  python3 -m venv "$venv"
fi
"$py" -m pip install --quiet --disable-pip-version-check -r scripts/requirements-test.txt

step "Rust toolchain components"
for comp in rustfmt clippy; do
  if ! rustup component list --installed 2>/dev/null | grep -q "^$comp"; then
    rustup component add "$comp"
  fi
done

if [ -f tests/data/gen_golden.py ]; then
  step "golden data from scipy (tests/data/gen_golden.py)"
  "$py" tests/data/gen_golden.py
fi

step "CAN vectors from cantools / autosar-e2e (crates/sbw-can/tests/data/gen_can_vectors.py)"
"$py" crates/sbw-can/tests/data/gen_can_vectors.py

step "cargo fmt --check"
cargo fmt --all -- --check

step "cargo clippy (deny warnings)"
cargo clippy --workspace --all-targets -- -D warnings

step "cargo test --workspace"
cargo test --workspace

step "docs build (deny warnings)"
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps --quiet

step "embedded build: sbw-core for thumbv7em-none-eabihf without std"
target=thumbv7em-none-eabihf
if ! rustup target list --installed 2>/dev/null | grep -q "^$target\$"; then
  rustup target add "$target" || true
fi
if rustup target list --installed 2>/dev/null | grep -q "^$target\$"; then
  cargo build -p sbw-core --no-default-features --target "$target"
  cargo build -p sbw-can --no-default-features --target "$target"
else
  echo "WARNING: target $target could not be installed; proving no_std on the host instead" >&2
  cargo build -p sbw-core --no-default-features
fi

if rustup target list --installed 2>/dev/null | grep -q "^$target\$"; then
  step "firmware example (examples/firmware) for $target: build and .text size"
  # Its own workspace (not part of the host build); the script builds it
  # and reads the section sizes from the ELF.
  "$py" scripts/bench_report.py --firmware-only
fi

step "C firmware on an emulated Cortex-M4F (scripts/firmware_c.sh): checksums == host, instructions per step"
bash scripts/firmware_c.sh

if [ -f crates/sbw-py/pyproject.toml ]; then
  step "Python bindings: pip install ./crates/sbw-py"
  "$py" -m pip install --quiet --disable-pip-version-check --force-reinstall --no-deps ./crates/sbw-py
  step "stubs: mypy.stubtest sbw"
  allow=()
  [ -f crates/sbw-py/stubtest-allowlist.txt ] && allow=(--allowlist "$root/crates/sbw-py/stubtest-allowlist.txt")
  # Run outside the tree so the installed wheel, not a source folder, is imported.
  (cd "$venv" && "$py" -m mypy.stubtest sbw "${allow[@]}")
  step "pytest (bindings against scipy / python-control)"
  "$py" -m pytest -q crates/sbw-py/tests
  step "figure report: python -m sbw.report on the defaults"
  report="$root/target/sbw-report"
  rm -rf "$report"
  (cd "$venv" && "$py" -m sbw.report --out "$report")
  for f in fig2_passive fig2_reference fig2_motor fig4b_bandwidth_vs_j_arm \
    fig4c_contact_pm_vs_c_arm fig5_position_gain_grid fig6_tracking \
    bode_L_O bode_L_in_M bode_L_o_M bode_L_in_theta bode_L_o_theta \
    bode_L_d_open_loop bode_L_d_torque bode_L_d_position; do
    png="$report/$f.png"
    # A PNG signature and more than 10 kB (a drawn figure, not a blank canvas).
    if [ "$(head -c 8 "$png" 2>/dev/null | od -An -tx1 | tr -d ' \n')" != "89504e470d0a1a0a" ] \
      || [ "$(wc -c < "$png")" -le 10000 ]; then
      echo "report: $png is missing or not a drawn PNG" >&2
      exit 1
    fi
  done
  grep -q '^## Targets' "$report/reproduction.md"
  echo "report: 15 figures and reproduction.md in $report"
fi

step "pytest (logs of the sbw binary read back by the Python mcap reader and python-can)"
# The debug binary `cargo test` built for tests/cli.rs (opt-level 1).
SBW_BIN="$root/target/debug/sbw" "$py" -m pytest -q tests/python

step "SocketCAN on a real kernel: vcan0 in a qemu guest (scripts/socketcan_vm.sh)"
# Boots Debian's kernel in software emulation; installs what it needs;
# fails (never skips) where the guest cannot boot.
SBW_PY="$py" bash scripts/socketcan_vm.sh

step "all tests passed"
