//! `include/sbw.h` is generated: cbindgen (as a library, the version
//! pinned in `Cargo.toml`) regenerates it from this crate with
//! `cbindgen.toml`, and the committed header must equal it byte for byte.
//!
//! After changing the C ABI, write the new header with
//!
//! ```sh
//! SBW_WRITE_HEADER=1 cargo test -p sbw-ffi --test header
//! ```

use std::path::Path;

#[test]
fn committed_header_is_what_cbindgen_generates() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(dir.join("cbindgen.toml"))
        .unwrap_or_else(|e| panic!("cbindgen.toml: {e}"));
    let mut generated = Vec::new();
    cbindgen::Builder::new()
        .with_crate(dir)
        .with_config(config)
        .generate()
        .unwrap_or_else(|e| panic!("cbindgen could not generate the header: {e}"))
        .write(&mut generated);
    let path = dir.join("include").join("sbw.h");
    if std::env::var_os("SBW_WRITE_HEADER").is_some() {
        std::fs::write(&path, &generated).unwrap();
        eprintln!("wrote {}", path.display());
        return;
    }
    let committed = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    if committed != generated {
        let (c, g) = (
            String::from_utf8_lossy(&committed),
            String::from_utf8_lossy(&generated),
        );
        let first = c
            .lines()
            .zip(g.lines())
            .position(|(a, b)| a != b)
            .unwrap_or_else(|| c.lines().count().min(g.lines().count()));
        panic!(
            "{} is stale (first difference at line {}: committed {:?}, generated {:?}); \
             regenerate it: SBW_WRITE_HEADER=1 cargo test -p sbw-ffi --test header",
            path.display(),
            first + 1,
            c.lines().nth(first),
            g.lines().nth(first),
        );
    }
}
