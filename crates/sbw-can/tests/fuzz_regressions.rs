//! Inputs the fuzz targets (`fuzz/`, `scripts/fuzz.sh`) found, kept as
//! regression tests.

use std::path::Path;

use sbw_can::log::read::read_mcap_bytes;

/// `fuzz/log_reader`, 2026-12-12: an `sbw simulate` MCAP log with a few
/// bytes changed inside a chunk makes the `mcap` crate (0.26) allocate a
/// record field of its declared length, 3 GiB, before it checks that the
/// bytes are there — an out-of-memory abort instead of an error. Not fixed
/// yet: a reader-side guard needs the per-record layouts (or a fix
/// upstream). Run with `--ignored` once it is; the log must then be
/// refused with an error.
#[test]
#[ignore = "known: mcap 0.26 allocates a 3 GiB field from a corrupted chunk (found by fuzz/log_reader)"]
fn a_corrupted_chunk_is_an_error_not_an_allocation_of_its_declared_size() {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/fuzz/log_reader-oom-3gib.mcap");
    let bytes = std::fs::read(&p).unwrap();
    assert!(read_mcap_bytes(&p, &bytes).is_err());
}
