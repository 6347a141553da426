#!/usr/bin/env bash
# The C ABI's header is generated: regenerate crates/sbw-ffi/include/sbw.h
# with cbindgen and fail if it differs from the committed one.
#
#   scripts/check_sbw_h.sh           # check (what scripts/test.sh runs)
#   scripts/check_sbw_h.sh --write   # regenerate the committed header
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
# Pinned: another cbindgen version formats the header differently. A first
# install compiles it (minutes, once per machine; ~/.cargo/bin keeps it).
version=0.29.4
if [ "$(cbindgen --version 2>/dev/null)" != "cbindgen $version" ]; then
  cargo install --locked cbindgen --version "$version"
fi
header=crates/sbw-ffi/include/sbw.h
mkdir -p target
cbindgen --quiet --config crates/sbw-ffi/cbindgen.toml --crate sbw-ffi --output target/sbw.h
if [ "${1:-}" = "--write" ]; then
  cp target/sbw.h "$header"
  echo "wrote $header"
elif ! diff -u "$header" target/sbw.h; then
  echo "check_sbw_h: $header is stale: run scripts/check_sbw_h.sh --write" >&2
  exit 1
else
  echo "check_sbw_h: $header is up to date (cbindgen $version)"
fi
