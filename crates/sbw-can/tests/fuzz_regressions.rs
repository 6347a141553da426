//! Inputs the fuzz targets (`fuzz/`, `scripts/fuzz.sh`) found, kept as
//! regression tests.
//!
//! Both come from `fuzz/log_reader` (2026-12-12): an `sbw simulate` MCAP
//! log with a few bytes changed makes the `mcap` crate (0.26) allocate a
//! record field of its declared length — gigabytes — before it checks that
//! the bytes are there: an out-of-memory abort instead of an error. Not
//! fixed yet: a reader-side guard needs the per-record layouts (string
//! lengths in Schema, Channel and Metadata records, also inside
//! decompressed chunks), or a fix upstream. Run with `--ignored` once it
//! is; each log must then be refused with an error.

use std::path::Path;

use sbw_can::log::read::read_mcap_bytes;

fn refused(name: &str) {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/fuzz")
        .join(name);
    let bytes = std::fs::read(&p).unwrap();
    assert!(read_mcap_bytes(&p, &bytes).is_err());
}

/// A corrupted chunk whose inner record claims a 3 GiB field.
#[test]
#[ignore = "known: mcap 0.26 allocates a 3 GiB field from a corrupted chunk (found by fuzz/log_reader)"]
fn a_corrupted_chunk_is_an_error_not_an_allocation_of_its_declared_size() {
    refused("log_reader-oom-3gib.mcap");
}

/// A Metadata record whose string-map entry claims ~4 GB
/// (`mcap::records::parse_string_map`), found again at 10⁶ runs.
#[test]
#[ignore = "known: mcap 0.26 allocates a 4 GB metadata string from a corrupted record (found by fuzz/log_reader)"]
fn a_corrupted_metadata_record_is_an_error_not_an_allocation() {
    refused("log_reader-oom-4gib-metadata.mcap");
}
