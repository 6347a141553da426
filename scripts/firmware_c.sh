#!/usr/bin/env bash
# The C firmware example on an emulated Cortex-M4F (examples/firmware-c):
# build the thumbv7em staticlib of crates/sbw-ffi and the C image, run it
# under qemu-system-arm (mps2-an386) with semihosting, require its command
# checksums to equal the host's (the Rust API), and count the instructions
# per step call in qemu's execution trace (checked on a loop of known
# length). Installs what it needs; fails, never skips, when it cannot.
#
#   scripts/firmware_c.sh            # from the repository root or anywhere
#   scripts/firmware_c.sh --docs     # and write docs/cortex-m4f.md
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
root=$(pwd)
target=thumbv7em-none-eabihf
out="$root/target/firmware-c"
mkdir -p "$out"

die() { echo "firmware_c: FAILED: $*" >&2; exit 1; }

# Tools: Debian's gcc-arm-none-eabi (with its binutils) and qemu-system-arm.
need=()
command -v arm-none-eabi-gcc >/dev/null || need+=(gcc-arm-none-eabi)
command -v qemu-system-arm >/dev/null || need+=(qemu-system-arm)
command -v make >/dev/null || need+=(make)
if [ ${#need[@]} -gt 0 ]; then
  echo "firmware_c: installing ${need[*]} (apt-get)"
  sudo=""
  [ "$(id -u)" -ne 0 ] && sudo="sudo"
  if ! { $sudo apt-get update -qq && DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq "${need[@]}"; }; then
    die "could not install ${need[*]}; install them (Debian: apt-get install ${need[*]}) and re-run"
  fi
fi
for t in arm-none-eabi-gcc arm-none-eabi-nm arm-none-eabi-objdump arm-none-eabi-size qemu-system-arm python3; do
  command -v "$t" >/dev/null || die "$t not found after installing"
done
qemu-system-arm -M help | grep -q '^mps2-an386' || die "this qemu-system-arm has no mps2-an386 machine"
if ! rustup target list --installed 2>/dev/null | grep -q "^$target\$"; then
  rustup target add "$target" || die "rustup cannot add $target"
fi

echo "==> staticlib for $target (cargo --profile ffi, no std)"
cargo build -q -p sbw-ffi --no-default-features --target "$target" --profile ffi
lib="$root/target/$target/ffi/libsbw_ffi.a"
[ -f "$lib" ] || die "$lib was not built"

echo "==> C image (arm-none-eabi-gcc, examples/firmware-c)"
make -s -C examples/firmware-c ROOT="$root" LIB="$lib" OUT="$out"
elf="$out/firmware.elf"

qemu=(qemu-system-arm -M mps2-an386 -display none -monitor none -serial none
  -semihosting-config enable=on,target=native -kernel "$elf")

echo "==> run under qemu (mps2-an386, semihosting)"
# Semihosting output (SYS_WRITE0) reaches qemu's stderr.
timeout 120 "${qemu[@]}" > "$out/run.txt" 2>&1 || die "the image exited with a failure: $(cat "$out/run.txt")"
cat "$out/run.txt"
grep -q '^firmware-c: done$' "$out/run.txt" || die "the image did not finish"

echo "==> host checksums (Rust API, crates/sbw-ffi/examples/firmware_checksum.rs)"
cargo run -q -p sbw-ffi --example firmware_checksum > "$out/host.txt"
if ! diff <(grep '^checksum' "$out/host.txt") <(grep '^checksum' "$out/run.txt"); then
  die "the emulator's checksums differ from the host's (above: < host, > emulator)"
fi
echo "checksums: emulator == host for $(grep -c '^checksum' "$out/host.txt") objects"

echo "==> instructions per call (qemu exec traces: per instruction, and per translation block)"
# Second method first, to a file (~80 MB, read twice, removed after); the
# per-instruction trace (~650 MB) streams through a fifo.
tb="$out/trace-tb.log"
timeout 300 "${qemu[@]}" -d in_asm,exec,nochain -D "$tb" > /dev/null 2>&1 || die "the translation-block trace run failed"
fifo="$out/trace.fifo"
rm -f "$fifo"
mkfifo "$fifo"
python3 examples/firmware-c/count_instructions.py "$elf" "$fifo" --tb "$tb" --json "$out/counts.json" &
counter=$!
timeout 300 "${qemu[@]}" -singlestep -d exec,nochain -D "$fifo" > /dev/null 2>&1 || true
wait "$counter" || { rm -f "$fifo" "$tb"; die "the instruction count failed (above)"; }
rm -f "$fifo" "$tb"

echo "==> sizes"
arm-none-eabi-size -A "$elf" | grep -E '^(\.text|\.data|\.bss|\.vectors) '

# The Cortex-M4F section of docs/performance.md; `--docs` also writes the
# committed copy, docs/cortex-m4f.md (scripts/bench_report.py includes it).
python3 examples/firmware-c/report.py "$out" "$out/cortex-m4f.md"
if [ "${1:-}" = "--docs" ]; then
  cp "$out/cortex-m4f.md" docs/cortex-m4f.md
  echo "wrote docs/cortex-m4f.md"
fi
echo "firmware_c: passed"
