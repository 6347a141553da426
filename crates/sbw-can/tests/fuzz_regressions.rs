//! Inputs the fuzz targets (`fuzz/`, `scripts/fuzz.sh`) found, kept as
//! regression tests.
//!
//! Both come from `fuzz/log_reader` (2026-12-12): an `sbw simulate` MCAP
//! log with a few bytes changed made the `mcap` crate (0.26) allocate a
//! record field of its declared length — gigabytes, a string of the `sbw`
//! Metadata record in both — before it checked that the bytes are there:
//! an out-of-memory abort instead of an error. The reader now checks every
//! length prefix first (`sbw_can::log::guard`), and so does `sbw log
//! recover`: each log is refused with an error naming the record, and no
//! allocation comes near the declared size (a counting allocator records
//! the largest one; on Linux an unguarded multi-gigabyte allocation may
//! well succeed lazily, so the error alone would not show the guard
//! works).
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};

use sbw_can::log::read::{read_mcap_bytes, ReadError};
use sbw_can::log::recover::{recover_from, End};

struct Largest;

static LARGEST: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards every call unchanged to the system allocator, which
// upholds the `GlobalAlloc` contract; the counter has no effect on memory.
unsafe impl GlobalAlloc for Largest {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        LARGEST.fetch_max(layout.size(), Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        LARGEST.fetch_max(new_size, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Largest = Largest;

/// The largest single allocation any test of this binary may make (the
/// inputs are 9 and 14 kB; a decompressed chunk of the writer is ~1 MiB).
const BOUND: usize = 8 << 20;

fn refused(name: &str, record: &str) {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/fuzz")
        .join(name);
    let bytes = std::fs::read(&p).unwrap();
    let e = read_mcap_bytes(&p, &bytes).unwrap_err();
    let ReadError::Damaged { error, .. } = &e else {
        panic!("{name}: {e:?}")
    };
    assert_eq!(error.record, record, "{e}");
    assert!(
        e.to_string().contains("corrupt MCAP file") && error.message.contains("claims"),
        "{e}"
    );
    // The recovery reads the same file front to back: it keeps what comes
    // before the damaged record and stops there.
    let (r, _) = recover_from(
        bytes.as_slice(),
        bytes.len() as u64,
        std::io::Cursor::new(Vec::new()),
    )
    .unwrap();
    let End::Damaged(d) = &r.end else {
        panic!("{name}: {}", r.end)
    };
    assert_eq!(d.record, error.record, "{d}");
    assert!(r.kept_bytes < bytes.len() as u64);
    let largest = LARGEST.load(Ordering::Relaxed);
    assert!(largest < BOUND, "{name}: an allocation of {largest} bytes");
    println!("{name}: {e}; largest allocation so far {largest} bytes");
}

/// A Metadata record whose name claims 3 GiB (first described as a
/// corrupted chunk: the guard shows it is the top-level Metadata record at
/// byte 546, after the first chunk).
#[test]
fn a_metadata_name_claiming_3_gib_is_an_error_not_an_allocation() {
    refused("log_reader-oom-3gib.mcap", "Metadata");
}

/// A Metadata record whose string-map entry claims ~4 GB
/// (`mcap::records::parse_string_map`), found again at 10⁶ runs.
#[test]
fn a_corrupted_metadata_record_is_an_error_not_an_allocation() {
    refused("log_reader-oom-4gib-metadata.mcap", "Metadata");
}

/// A chunk whose decompressed records hold a Footer and, after it, a
/// record claiming 8·10¹⁸ bytes (found at 4·10⁶ runs, after the guard): the
/// guard had stopped its walk at the Footer inside the chunk, the `mcap`
/// crate read on and reserved the claimed length.
#[test]
fn a_record_after_a_footer_inside_a_chunk_is_an_error_not_an_allocation() {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/fuzz/log_reader-chunk-size-8eb.mcap");
    let bytes = std::fs::read(&p).unwrap();
    let e = read_mcap_bytes(&p, &bytes).unwrap_err();
    let ReadError::Damaged { error, .. } = &e else {
        panic!("{e:?}")
    };
    assert_eq!(error.chunk, Some(34), "{e}");
    assert!(error.message.contains("claims"), "{e}");
    let largest = LARGEST.load(Ordering::Relaxed);
    assert!(largest < BOUND, "an allocation of {largest} bytes");
    println!("{e}; largest allocation so far {largest} bytes");
}
