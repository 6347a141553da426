#!/usr/bin/env bash
# Set up a virtual CAN interface for sbw-can's `vcan_tests` feature:
#
#   scripts/vcan.sh            # vcan0
#   scripts/vcan.sh vcan1      # another name
#   cargo test -p sbw-can --features vcan_tests
#
# Needs root (uses sudo when not root) and a kernel with CAN + vcan
# support; exits non-zero with a message where the kernel has none.
set -euo pipefail
iface=${1:-vcan0}
as_root=()
[ "$(id -u)" -eq 0 ] || as_root=(sudo)

if ip link show "$iface" >/dev/null 2>&1; then
  "${as_root[@]}" ip link set up "$iface"
  echo "$iface exists and is up"
  exit 0
fi
# vcan may be a module (load it) or built in (nothing to load).
if command -v modprobe >/dev/null 2>&1; then
  "${as_root[@]}" modprobe vcan 2>/dev/null || true
fi
if ! "${as_root[@]}" ip link add dev "$iface" type vcan 2>/dev/null; then
  echo "vcan.sh: cannot create $iface: this kernel has no vcan support" \
       "(modprobe vcan; ip link add dev $iface type vcan failed)." \
       "Tests behind the vcan_tests feature cannot run here." >&2
  exit 1
fi
"${as_root[@]}" ip link set up "$iface"
echo "$iface is up"
