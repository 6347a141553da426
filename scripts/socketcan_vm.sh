#!/usr/bin/env bash
# The SocketCAN step: sbw on a real Linux CAN stack (vcan0) inside a
# Debian kernel booted under qemu, because the machines' own kernel has no
# CAN.
#
#   scripts/socketcan_vm.sh                 # build, boot, run, check
#   SBW_VM_TIMEOUT=400 scripts/socketcan_vm.sh   # a longer hard limit [s]
#   SBW_VENDOR_DBC=path scripts/socketcan_vm.sh  # the vendor's ODrive DBC
#                                  # (default ../shared/ref/odrive-cansimple.dbc)
#
# 1. Installs what it needs from Debian when missing (qemu-system-x86,
#    busybox-static, can-utils, cpio) and fetches the kernel that
#    linux-image-amd64 depends on (apt-get download, unpacked with dpkg-deb;
#    cached under target/socketcan-vm/kernel/).
# 2. Builds the release `sbw` and sbw-can's `vcan_tests` test binary.
# 3. Packs an initramfs: busybox, the modules can, can-raw, can-dev, vcan,
#    the binaries, can-utils, the shared libraries `ldd` lists, and
#    scripts/vm/{init,guest.sh}.
# 4. Boots it in software emulation (never -enable-kvm: it hangs at early
#    boot on these machines) under a hard timeout. The guest runs the cases
#    of scripts/vm/guest.sh and prints its results, files (base64) and its
#    exit status (`SBW-VM-RC=n`) on the serial console.
# 5. Checks on the host what came back (scripts/vm/check_guest.py):
#    every case's status, the cantools decode of the candump captures
#    against the MCAP logs, the injected frames, the flood, the timing.
#
# A machine that cannot boot the guest makes this step fail with the
# reason; it is never skipped.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
root=$(pwd)
work="$root/target/socketcan-vm"
timeout_s=${SBW_VM_TIMEOUT:-300}
py=${SBW_PY:-$root/.venv/bin/python}
[ -x "$py" ] || py=python3
t_start=$(date +%s)

say() { printf 'socketcan-vm: %s\n' "$*"; }
die() { printf 'socketcan-vm: FAILED: %s\n' "$*" >&2; exit 1; }

# --- 1. Debian packages ------------------------------------------------------
as_root=()
[ "$(id -u)" -eq 0 ] || as_root=(sudo)
apt_updated=0
apt_update_once() {
  if [ "$apt_updated" -eq 0 ]; then
    "${as_root[@]}" apt-get update -qq || die "apt-get update failed"
    apt_updated=1
  fi
}
need=()
command -v qemu-system-x86_64 >/dev/null || need+=(qemu-system-x86)
# The static busybox (the dynamic one would need its libraries too).
[ -x /bin/busybox ] && ! ldd /bin/busybox >/dev/null 2>&1 || need+=(busybox-static)
command -v candump >/dev/null && command -v cansend >/dev/null \
  && command -v cangen >/dev/null || need+=(can-utils)
command -v cpio >/dev/null || need+=(cpio)
if [ ${#need[@]} -gt 0 ]; then
  say "installing ${need[*]}"
  apt_update_once
  DEBIAN_FRONTEND=noninteractive "${as_root[@]}" apt-get install -y -qq "${need[@]}" >/dev/null \
    || die "apt-get install ${need[*]} failed"
fi

# --- the kernel ---------------------------------------------------------------
kver_pkg() { apt-cache depends linux-image-amd64 2>/dev/null | awk '/Depends: linux-image-[0-9]/ {print $2; exit}'; }
pkg=$(kver_pkg)
if [ -z "$pkg" ]; then
  apt_update_once
  pkg=$(kver_pkg)
fi
[ -n "$pkg" ] || die "apt-cache cannot tell which kernel linux-image-amd64 depends on"
kdir="$work/kernel/$pkg"
mods=(can can-raw can-dev vcan)
if [ ! -s "$kdir/vmlinuz" ] || [ ! -s "$kdir/vcan.ko" ]; then
  say "fetching $pkg"
  rm -rf "$work/kernel"
  mkdir -p "$kdir" "$work/dl"
  (cd "$work/dl" && apt-get download "$pkg" >/dev/null 2>&1) || die "apt-get download $pkg failed"
  deb=$(ls "$work"/dl/"$pkg"_*.deb)
  # Unpack only the kernel image and the CAN modules (dpkg-deb -x of the
  # whole package writes some 400 MB the guest never uses).
  unpack="$work/dl/x"
  mkdir -p "$unpack"
  dpkg-deb --fsys-tarfile "$deb" | tar -x -C "$unpack" --wildcards \
    './boot/vmlinuz-*' './lib/modules/*/kernel/net/can/*' './lib/modules/*/kernel/drivers/net/can/*' \
    || die "unpacking $deb failed"
  cp "$unpack"/boot/vmlinuz-* "$kdir/vmlinuz"
  for m in "${mods[@]}"; do
    f=$(find "$unpack/lib/modules" \( -name "$m.ko" -o -name "$m.ko.xz" -o -name "$m.ko.zst" -o -name "$m.ko.gz" \) | head -1)
    [ -n "$f" ] || die "$pkg has no module $m"
    # busybox insmod reads plain ELF modules only: decompress here.
    case "$f" in
      *.xz) xz -dc "$f" > "$kdir/$m.ko" ;;
      *.zst) zstd -qdc "$f" > "$kdir/$m.ko" ;;
      *.gz) gzip -dc "$f" > "$kdir/$m.ko" ;;
      *) cp "$f" "$kdir/$m.ko" ;;
    esac
  done
  rm -rf "$work/dl"
fi

# --- 2. the binaries under test ---------------------------------------------
say "building the release sbw and the vcan_tests test binary"
cargo build --release --quiet --bin sbw
vcan_test=$(cargo test --release --quiet -p sbw-can --features vcan_tests --test vcan --no-run \
  --message-format=json | "$py" -c '
import json, sys
for line in sys.stdin:
    m = json.loads(line)
    if m.get("reason") == "compiler-artifact" and m.get("executable") and m["target"]["name"] == "vcan":
        print(m["executable"])')
[ -x "$vcan_test" ] || die "no vcan_tests test binary was built"

# --- 3. the initramfs ---------------------------------------------------------
ramfs="$work/root"
rm -rf "$ramfs"
mkdir -p "$ramfs"/{bin,dev,proc,sys,tmp,lib/modules}
cp /bin/busybox "$ramfs/bin/busybox"
# Debug info is a third of the binary and useless in the guest.
objcopy --strip-debug "$root/target/release/sbw" "$ramfs/bin/sbw"
objcopy --strip-debug "$vcan_test" "$ramfs/bin/vcan_tests"
bins=("$ramfs/bin/sbw" "$ramfs/bin/vcan_tests")
for t in candump cansend cangen; do
  cp "$(command -v $t)" "$ramfs/bin/$t"
  bins+=("$ramfs/bin/$t")
done
for b in "${bins[@]}"; do
  ldd "$b" | awk '/=> \// {print $3} /^\t\/[^ ]+ \(/ {print $1}'
done | sort -u | while read -r lib; do
  cp -L --parents "$lib" "$ramfs/"
done
for m in "${mods[@]}"; do cp "$kdir/$m.ko" "$ramfs/lib/modules/"; done
cp scripts/vm/init "$ramfs/init"
cp scripts/vm/guest.sh "$ramfs/guest.sh"
chmod +x "$ramfs/init"
(cd "$ramfs" && find . | cpio -o -H newc --quiet | gzip -1) > "$work/initrd.gz"
say "initramfs $(du -h "$work/initrd.gz" | cut -f1) ($pkg)"

# --- 4. boot --------------------------------------------------------------------
console="$work/console.log"
rm -f "$console"
say "booting $pkg under qemu (software emulation, at most ${timeout_s} s)"
t_boot=$(date +%s)
set +e
timeout --foreground -k 5 "$timeout_s" qemu-system-x86_64 -m 1024 -smp 2 \
  -kernel "$kdir/vmlinuz" -initrd "$work/initrd.gz" \
  -append "console=ttyS0 edd=off quiet panic=-1" \
  -nographic -no-reboot -nic none -monitor none -serial stdio \
  < /dev/null > "$console" 2>&1
qemu_rc=$?
set -e
t_guest=$(( $(date +%s) - t_boot ))
rm -rf "$ramfs"

# The guest's own lines, for the reader of the test log (files elided,
# the firmware's screen control dropped).
tr -d '\r' < "$console" | sed -n '/SBW-VM-UP/,$p' | sed '/^SBW-FILE-BEGIN/,/^SBW-FILE-END/d' | sed 's/^/  guest| /'

if [ "$qemu_rc" -eq 124 ] || [ "$qemu_rc" -eq 137 ]; then
  die "the guest did not finish within ${timeout_s} s (console: $console; last lines above)"
fi
if ! grep -q 'SBW-VM-UP' "$console"; then
  tail -20 "$console" >&2
  die "the guest did not come up (qemu exit $qemu_rc; console: $console)"
fi
vm_rc=$(tr -d '\r' < "$console" | sed -n 's/^SBW-VM-RC=\([0-9]*\)$/\1/p' | tail -1)
[ -n "$vm_rc" ] || die "the guest ended without reporting its status (qemu exit $qemu_rc; console: $console)"

# --- 5. host-side checks ------------------------------------------------------
say "guest finished in ${t_guest} s with status $vm_rc; checking its results"
set +e
"$py" scripts/vm/check_guest.py --console "$console" --out "$work/results" \
  --dbc-dir crates/sbw-can/dbc --vendor-dbc "${SBW_VENDOR_DBC:-$root/../shared/ref/odrive-cansimple.dbc}" \
  --sbw "$root/target/release/sbw" --guest-seconds "$t_guest"
check_rc=$?
set -e
say "wall time $(( $(date +%s) - t_start )) s (guest ${t_guest} s)"
[ "$vm_rc" -eq 0 ] || die "a case in the guest failed (status $vm_rc, see SBW-CASE lines above)"
[ "$check_rc" -eq 0 ] || die "the host-side checks failed"
say "passed"
