//! Length checks on MCAP records before the `mcap` crate parses them.
//!
//! The `mcap` crate (0.26) allocates a string, a byte field or a chunk's
//! decompression buffer of the size its length prefix *declares* before it
//! checks that the bytes are there, so a corrupted length — a 4 GB
//! metadata string in a 9 kB file — is an out-of-memory abort rather than
//! an error (`tests/fuzz_regressions.rs` holds such files). This module
//! walks the records itself and checks every length prefix against the
//! bytes left in its record (every string, string map, byte field and
//! nested record), top level and inside chunks, and decompresses a chunk
//! only up to its declared uncompressed size, itself capped at
//! [`MAX_CHUNK_BYTES`]. A record that passes can be
//! handed to `mcap::parse_record` and the crate's readers: they then
//! allocate no more than the file holds (or a chunk decompresses to).
//!
//! The checks follow the record layouts of the MCAP specification (one
//! function per opcode, [`check_record`]); UTF-8, CRCs and the meaning of
//! the fields are left to the parser.
//!
//! ```
//! use sbw_can::log::guard::{check_record, op};
//! // A Metadata record: name "sbw", then a string map claiming 4 GB.
//! let mut body = Vec::new();
//! body.extend_from_slice(&3u32.to_le_bytes());
//! body.extend_from_slice(b"sbw");
//! body.extend_from_slice(&4_000_000_000u32.to_le_bytes());
//! let e = check_record(op::METADATA, &body).unwrap_err();
//! assert!(e.contains("claims 4000000000 bytes"), "{e}");
//! ```

use std::fmt;
use std::io::Read;

/// MCAP opcodes (the specification's numbers).
pub mod op {
    /// Header.
    pub const HEADER: u8 = 0x01;
    /// Footer.
    pub const FOOTER: u8 = 0x02;
    /// Schema.
    pub const SCHEMA: u8 = 0x03;
    /// Channel.
    pub const CHANNEL: u8 = 0x04;
    /// Message.
    pub const MESSAGE: u8 = 0x05;
    /// Chunk.
    pub const CHUNK: u8 = 0x06;
    /// Message index.
    pub const MESSAGE_INDEX: u8 = 0x07;
    /// Chunk index.
    pub const CHUNK_INDEX: u8 = 0x08;
    /// Attachment.
    pub const ATTACHMENT: u8 = 0x09;
    /// Attachment index.
    pub const ATTACHMENT_INDEX: u8 = 0x0A;
    /// Statistics.
    pub const STATISTICS: u8 = 0x0B;
    /// Metadata.
    pub const METADATA: u8 = 0x0C;
    /// Metadata index.
    pub const METADATA_INDEX: u8 = 0x0D;
    /// Summary offset.
    pub const SUMMARY_OFFSET: u8 = 0x0E;
    /// Data end.
    pub const DATA_END: u8 = 0x0F;
}

/// The largest uncompressed chunk this reader accepts \[bytes\] (256 MiB;
/// the `sbw` writer's chunks are about 1 MiB, other writers' a few MiB).
/// A chunk declaring more is refused before anything is allocated.
pub const MAX_CHUNK_BYTES: u64 = 256 << 20;

/// The size of a record's opcode and length prefix \[bytes\].
pub const RECORD_HEADER: usize = 9;

/// The record's name, for messages.
#[must_use]
pub fn record_name(opcode: u8) -> &'static str {
    match opcode {
        op::HEADER => "Header",
        op::FOOTER => "Footer",
        op::SCHEMA => "Schema",
        op::CHANNEL => "Channel",
        op::MESSAGE => "Message",
        op::CHUNK => "Chunk",
        op::MESSAGE_INDEX => "MessageIndex",
        op::CHUNK_INDEX => "ChunkIndex",
        op::ATTACHMENT => "Attachment",
        op::ATTACHMENT_INDEX => "AttachmentIndex",
        op::STATISTICS => "Statistics",
        op::METADATA => "Metadata",
        op::METADATA_INDEX => "MetadataIndex",
        op::SUMMARY_OFFSET => "SummaryOffset",
        op::DATA_END => "DataEnd",
        _ => "unknown",
    }
}

/// A record that failed a check: which, where, and what is wrong.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RecordError {
    /// The record's name ([`record_name`]).
    pub record: &'static str,
    /// Its opcode.
    pub opcode: u8,
    /// Where the record starts: its byte offset in the file, or within the
    /// decompressed chunk when [`chunk`](Self::chunk) is set.
    pub offset: u64,
    /// The file offset of the chunk the record is in, if it is in one.
    pub chunk: Option<u64>,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for RecordError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} record ", self.record)?;
        if self.record == "unknown" {
            write!(f, "(opcode {:#04x}) ", self.opcode)?;
        }
        match self.chunk {
            Some(c) => write!(
                f,
                "at byte {} of the chunk at byte {c}: {}",
                self.offset, self.message
            ),
            None => write!(f, "at byte {}: {}", self.offset, self.message),
        }
    }
}

impl std::error::Error for RecordError {}

/// A cursor over one record's body that checks each field against what is
/// left.
struct Fields<'a> {
    body: &'a [u8],
    pos: usize,
    /// What `body` is, for messages: "the record" or a map.
    scope: &'static str,
}

impl<'a> Fields<'a> {
    fn new(body: &'a [u8]) -> Self {
        Fields {
            body,
            pos: 0,
            scope: "the record",
        }
    }

    fn left(&self) -> usize {
        self.body.len() - self.pos
    }

    fn take(&mut self, n: u64, what: &str) -> Result<&'a [u8], String> {
        let left = self.left();
        if n > left as u64 {
            return Err(format!(
                "{what} claims {n} bytes, {left} remain in {}",
                self.scope
            ));
        }
        let s = &self.body[self.pos..self.pos + n as usize];
        self.pos += n as usize;
        Ok(s)
    }

    fn fixed(&mut self, n: usize, what: &str) -> Result<&'a [u8], String> {
        let left = self.left();
        if n > left {
            return Err(format!(
                "{what} needs {n} bytes, {left} remain in {}",
                self.scope
            ));
        }
        self.take(n as u64, what)
    }

    fn u32(&mut self, what: &str) -> Result<u32, String> {
        let b = self.fixed(4, what)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }

    fn u64(&mut self, what: &str) -> Result<u64, String> {
        let b = self.fixed(8, what)?;
        let mut a = [0; 8];
        a.copy_from_slice(b);
        Ok(u64::from_le_bytes(a))
    }

    /// A `uint32` length and that many bytes.
    fn string(&mut self, what: &str) -> Result<&'a [u8], String> {
        let n = self.u32(&format!("the length of {what}"))?;
        self.take(u64::from(n), what)
    }

    /// A `uint32` byte length and a map of strings within it.
    fn string_map(&mut self, what: &str) -> Result<(), String> {
        let n = self.u32(&format!("the length of {what}"))?;
        let region = self.take(u64::from(n), what)?;
        let mut inner = Fields {
            scope: "the map",
            ..Fields::new(region)
        };
        while inner.left() > 0 {
            inner.string(&format!("a key of {what}"))?;
            inner.string(&format!("a value of {what}"))?;
        }
        Ok(())
    }

    /// A `uint32` byte length and that many bytes of fixed-size entries.
    fn sized(&mut self, what: &str) -> Result<(), String> {
        let n = self.u32(&format!("the length of {what}"))?;
        self.take(u64::from(n), what).map(|_| ())
    }
}

/// Check the length prefixes of one record's body (`opcode` as in [`op`];
/// the body is what follows the 9-byte opcode and length). For a chunk
/// this checks its own fields, not the records it holds (see
/// [`chunk_data`] and [`walk_records`]). Unknown opcodes pass: readers skip them.
pub fn check_record(opcode: u8, body: &[u8]) -> Result<(), String> {
    let mut f = Fields::new(body);
    match opcode {
        op::HEADER => {
            f.string("the profile")?;
            f.string("the library")?;
        }
        op::FOOTER => {
            f.fixed(20, "the footer")?;
        }
        op::SCHEMA => {
            f.fixed(2, "the schema id")?;
            f.string("the name")?;
            f.string("the encoding")?;
            f.string("the data")?;
        }
        op::CHANNEL => {
            f.fixed(4, "the channel and schema ids")?;
            f.string("the topic")?;
            f.string("the message encoding")?;
            f.string_map("the metadata")?;
        }
        op::MESSAGE => {
            f.fixed(22, "the message header")?;
        }
        op::CHUNK => {
            f.fixed(28, "the chunk header")?;
            f.string("the compression")?;
            let n = f.u64("the length of the records")?;
            f.take(n, "the records")?;
        }
        op::MESSAGE_INDEX => {
            f.fixed(2, "the channel id")?;
            f.sized("the index entries")?;
        }
        op::CHUNK_INDEX => {
            f.fixed(32, "the chunk index's times and offsets")?;
            f.sized("the message index offsets")?;
            f.fixed(8, "the message index length")?;
            f.string("the compression")?;
            f.fixed(16, "the chunk sizes")?;
        }
        op::ATTACHMENT => {
            f.fixed(16, "the attachment times")?;
            f.string("the name")?;
            f.string("the media type")?;
            let n = f.u64("the length of the data")?;
            f.take(n, "the data")?;
            f.fixed(4, "the CRC")?;
        }
        op::ATTACHMENT_INDEX => {
            f.fixed(40, "the attachment index's offsets and sizes")?;
            f.string("the name")?;
            f.string("the media type")?;
        }
        op::STATISTICS => {
            f.fixed(42, "the counts and times")?;
            f.sized("the channel message counts")?;
        }
        op::METADATA => {
            f.string("the name")?;
            f.string_map("the metadata")?;
        }
        op::METADATA_INDEX => {
            f.fixed(16, "the offset and length")?;
            f.string("the name")?;
        }
        op::SUMMARY_OFFSET => {
            f.fixed(17, "the summary offset")?;
        }
        op::DATA_END => {
            f.fixed(4, "the data section CRC")?;
        }
        _ => {}
    }
    Ok(())
}

/// A chunk's header fields, once [`check_record`] has passed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ChunkFields<'a> {
    /// Declared uncompressed size \[bytes\].
    pub uncompressed_size: u64,
    /// Declared CRC-32 of the uncompressed records (0: none).
    pub uncompressed_crc: u32,
    /// `""` or `"zstd"` (what this build reads) or another name.
    pub compression: &'a [u8],
    /// The compressed records.
    pub data: &'a [u8],
}

/// The fields of a chunk record's body (checked as in [`check_record`]).
pub fn chunk_fields(body: &[u8]) -> Result<ChunkFields<'_>, String> {
    check_record(op::CHUNK, body)?;
    let mut f = Fields::new(body);
    f.fixed(16, "the chunk times")?;
    let uncompressed_size = f.u64("the uncompressed size")?;
    let uncompressed_crc = f.u32("the uncompressed CRC")?;
    let compression = f.string("the compression")?;
    let n = f.u64("the length of the records")?;
    let data = f.take(n, "the records")?;
    Ok(ChunkFields {
        uncompressed_size,
        uncompressed_crc,
        compression,
        data,
    })
}

/// Decompress a chunk's records into `out` (cleared first), bounded by its
/// declared uncompressed size and [`MAX_CHUNK_BYTES`]: memory grows only
/// with what the data really decompresses to, and data that decompresses
/// to more (or less) than declared is an error. Returns the records
/// (`out`, or the chunk's own bytes when it is uncompressed).
pub fn chunk_data<'a>(chunk: &ChunkFields<'a>, out: &'a mut Vec<u8>) -> Result<&'a [u8], String> {
    let declared = chunk.uncompressed_size;
    if declared > MAX_CHUNK_BYTES {
        return Err(format!(
            "declares {declared} uncompressed bytes, more than this reader's limit of {MAX_CHUNK_BYTES}"
        ));
    }
    match chunk.compression {
        b"" => {
            if declared != chunk.data.len() as u64 {
                return Err(format!(
                    "uncompressed chunk of {} bytes declares {declared}",
                    chunk.data.len()
                ));
            }
            Ok(chunk.data)
        }
        b"zstd" => {
            out.clear();
            let decoder = zstd::stream::read::Decoder::with_buffer(chunk.data)
                .map_err(|e| format!("zstd: {e}"))?;
            // One byte more than declared, to tell "more" from "exactly".
            decoder
                .take(declared + 1)
                .read_to_end(out)
                .map_err(|e| format!("the zstd data does not decompress: {e}"))?;
            if out.len() as u64 != declared {
                return Err(format!(
                    "decompresses to {}{} bytes, declares {declared}",
                    if out.len() as u64 > declared {
                        "more than "
                    } else {
                        ""
                    },
                    out.len().min(declared as usize)
                ));
            }
            Ok(out.as_slice())
        }
        other => Err(format!(
            "compression `{}` is not supported (only zstd or none)",
            String::from_utf8_lossy(other)
        )),
    }
}

/// One record found by [`walk_records`].
#[derive(Clone, Copy, Debug)]
pub struct RawRecord<'a> {
    /// Its opcode.
    pub opcode: u8,
    /// Its offset in the buffer walked (the file, or the decompressed chunk).
    pub offset: u64,
    /// Its body (after the opcode and length).
    pub body: &'a [u8],
}

/// Walk the records of `buf` (a decompressed chunk, or a file's records
/// after the magic, `base` being the offset of `buf[0]` for messages),
/// checking each record's length against the buffer and its fields with
/// [`check_record`], and calling `visit` with every record that passes.
/// Stops at the end of the buffer, after a top-level Footer, or at the
/// first error.
pub fn walk_records<'a>(
    buf: &'a [u8],
    base: u64,
    chunk: Option<u64>,
    mut visit: impl FnMut(RawRecord<'a>) -> Result<(), RecordError>,
) -> Result<(), RecordError> {
    let mut pos = 0usize;
    while pos < buf.len() {
        let offset = base + pos as u64;
        let opcode = buf[pos];
        let err = |message: String| RecordError {
            record: record_name(opcode),
            opcode,
            offset,
            chunk,
            message,
        };
        let left = buf.len() - pos;
        if left < RECORD_HEADER {
            return Err(err(format!(
                "the record's opcode and length need {RECORD_HEADER} bytes, {left} remain"
            )));
        }
        let mut len = [0; 8];
        len.copy_from_slice(&buf[pos + 1..pos + RECORD_HEADER]);
        let len = u64::from_le_bytes(len);
        let avail = (left - RECORD_HEADER) as u64;
        if len > avail {
            return Err(err(format!(
                "the record claims {len} bytes, {avail} remain{}",
                if chunk.is_some() {
                    " in the chunk"
                } else {
                    " in the file"
                }
            )));
        }
        let body = &buf[pos + RECORD_HEADER..pos + RECORD_HEADER + len as usize];
        check_record(opcode, body).map_err(err)?;
        visit(RawRecord {
            opcode,
            offset,
            body,
        })?;
        pos += RECORD_HEADER + len as usize;
        // The file's records end at its Footer. Inside a chunk a Footer is
        // just a (misplaced) record: the `mcap` crate reads on past it, so
        // the walk must check what follows too (e.g. a chunk with a Footer
        // and then a record claiming 8·10¹⁸ bytes).
        if opcode == op::FOOTER && chunk.is_none() {
            break;
        }
    }
    Ok(())
}

/// Check a whole MCAP file held in memory: every top-level record and
/// every record inside every chunk (each chunk decompressed, bounded, one
/// at a time). `bytes` starts with the magic. The file's end (footer and
/// closing magic) is not required: records stop at the Footer or at the
/// end of `bytes`.
///
/// ```
/// use sbw_can::log::guard::check_mcap;
/// let mut f = b"\x89MCAP0\r\n".to_vec();
/// f.push(0x01); // a Header record
/// f.extend_from_slice(&8u64.to_le_bytes());
/// f.extend_from_slice(&3_000_000_000u32.to_le_bytes()); // a 3 GB profile
/// f.extend_from_slice(&0u32.to_le_bytes());
/// let e = check_mcap(&f).unwrap_err();
/// assert_eq!(e.offset, 8);
/// assert!(e.to_string().starts_with("Header record at byte 8: the profile claims"), "{e}");
/// ```
pub fn check_mcap(bytes: &[u8]) -> Result<(), RecordError> {
    let magic = 8.min(bytes.len());
    let mut scratch = Vec::new();
    walk_records(&bytes[magic..], magic as u64, None, |r| {
        if r.opcode == op::CHUNK {
            let err = |message: String| RecordError {
                record: "Chunk",
                opcode: op::CHUNK,
                offset: r.offset,
                chunk: None,
                message,
            };
            let fields = chunk_fields(r.body).map_err(err)?;
            let data = chunk_data(&fields, &mut scratch).map_err(err)?;
            walk_records(data, 0, Some(r.offset), |_| Ok(()))?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(v: &str) -> Vec<u8> {
        let mut b = (v.len() as u32).to_le_bytes().to_vec();
        b.extend_from_slice(v.as_bytes());
        b
    }

    fn lying(n: u32) -> Vec<u8> {
        n.to_le_bytes().to_vec()
    }

    fn cat(parts: &[&[u8]]) -> Vec<u8> {
        parts.concat()
    }

    fn record(opcode: u8, body: &[u8]) -> Vec<u8> {
        let mut r = vec![opcode];
        r.extend_from_slice(&(body.len() as u64).to_le_bytes());
        r.extend_from_slice(body);
        r
    }

    fn refused(opcode: u8, body: &[u8], says: &str) {
        let e = check_record(opcode, body).unwrap_err();
        assert!(e.contains(says), "{}: {e}", record_name(opcode));
    }

    const BIG: u32 = 4_000_000_000;

    #[test]
    fn good_records_pass() {
        let map = cat(&[&s("k"), &s("v")]);
        let map = cat(&[&(map.len() as u32).to_le_bytes(), &map]);
        for (opcode, body) in [
            (op::HEADER, cat(&[&s(""), &s("sbw")])),
            (
                op::SCHEMA,
                cat(&[&[1, 0], &s("m"), &s("jsonschema"), &s("{}")]),
            ),
            (
                op::CHANNEL,
                cat(&[&[1, 0, 1, 0], &s("/m"), &s("json"), &map]),
            ),
            (op::METADATA, cat(&[&s("sbw"), &map])),
            (op::MESSAGE, vec![0; 30]),
            (op::DATA_END, vec![0; 4]),
        ] {
            check_record(opcode, &body).unwrap_or_else(|e| panic!("{opcode}: {e}"));
        }
    }

    #[test]
    fn a_schema_with_a_lying_length_is_refused() {
        refused(
            op::SCHEMA,
            &cat(&[&[1, 0], &lying(BIG)]),
            "the name claims 4000000000",
        );
        refused(
            op::SCHEMA,
            &cat(&[&[1, 0], &s("m"), &lying(BIG), b"json"]),
            "the encoding claims 4000000000 bytes, 4 remain",
        );
        refused(
            op::SCHEMA,
            &cat(&[&[1, 0], &s("m"), &s("j"), &lying(9), b"{}"]),
            "the data claims 9 bytes, 2 remain",
        );
        refused(op::SCHEMA, &[1], "the schema id needs 2 bytes, 1 remain");
    }

    #[test]
    fn a_channel_with_a_lying_length_is_refused() {
        let ids: &[u8] = &[1, 0, 1, 0];
        refused(op::CHANNEL, &cat(&[ids, &lying(BIG)]), "the topic claims");
        refused(
            op::CHANNEL,
            &cat(&[ids, &s("/m"), &lying(BIG)]),
            "the message encoding claims",
        );
        refused(
            op::CHANNEL,
            &cat(&[ids, &s("/m"), &s("json"), &lying(BIG)]),
            "the metadata claims 4000000000 bytes, 0 remain",
        );
        // A map whose own length fits but whose entry lies.
        let entry = cat(&[&lying(BIG), b"k"]);
        let map = cat(&[&(entry.len() as u32).to_le_bytes(), &entry]);
        refused(
            op::CHANNEL,
            &cat(&[ids, &s("/m"), &s("json"), &map]),
            "a key of the metadata claims 4000000000 bytes, 1 remain in the map",
        );
    }

    #[test]
    fn metadata_with_a_lying_length_is_refused() {
        refused(op::METADATA, &lying(BIG), "the name claims");
        let entry = cat(&[&s("k"), &lying(BIG), b"abc"]);
        let map = cat(&[&(entry.len() as u32).to_le_bytes(), &entry]);
        refused(
            op::METADATA,
            &cat(&[&s("sbw"), &map]),
            "a value of the metadata claims 4000000000 bytes, 3 remain in the map",
        );
    }

    #[test]
    fn the_other_records_with_a_lying_length_are_refused() {
        refused(
            op::HEADER,
            &cat(&[&s(""), &lying(BIG)]),
            "the library claims",
        );
        refused(
            op::ATTACHMENT,
            &cat(&[&[0; 16], &s("a"), &s("b"), &u64::MAX.to_le_bytes()]),
            "the data claims 18446744073709551615 bytes, 0 remain",
        );
        refused(
            op::ATTACHMENT_INDEX,
            &cat(&[&[0; 40], &lying(BIG)]),
            "the name claims",
        );
        refused(
            op::METADATA_INDEX,
            &cat(&[&[0; 16], &lying(BIG)]),
            "the name claims",
        );
        refused(
            op::CHUNK_INDEX,
            &cat(&[&[0; 32], &lying(BIG)]),
            "the message index offsets claims",
        );
        refused(
            op::CHUNK_INDEX,
            &cat(&[&[0; 32], &lying(0), &[0; 8], &lying(BIG)]),
            "the compression claims",
        );
        refused(
            op::STATISTICS,
            &cat(&[&[0; 42], &lying(BIG)]),
            "the channel message counts claims",
        );
        refused(
            op::MESSAGE_INDEX,
            &cat(&[&[1, 0], &lying(BIG)]),
            "the index entries claims",
        );
        refused(op::MESSAGE, &[0; 21], "the message header needs 22 bytes");
        refused(op::FOOTER, &[0; 19], "the footer needs 20 bytes");
        refused(
            op::CHUNK,
            &cat(&[&[0; 28], &lying(BIG)]),
            "the compression claims",
        );
        refused(
            op::CHUNK,
            &cat(&[&[0; 28], &s("zstd"), &u64::MAX.to_le_bytes()]),
            "the records claims 18446744073709551615 bytes, 0 remain",
        );
        // Unknown opcodes are skipped by readers, whatever they hold.
        check_record(0x80, &[1, 2, 3]).unwrap();
    }

    fn chunk(declared: u64, compression: &str, data: &[u8]) -> Vec<u8> {
        cat(&[
            &[0; 16],
            &declared.to_le_bytes(),
            &0u32.to_le_bytes(),
            &s(compression),
            &(data.len() as u64).to_le_bytes(),
            data,
        ])
    }

    #[test]
    fn a_chunk_decompresses_only_to_its_declared_size() {
        let inner = record(op::MESSAGE, &[0; 22]);
        let z = zstd::bulk::compress(&inner, 3).unwrap();
        let mut out = Vec::new();
        for (declared, says) in [
            (inner.len() as u64, None),
            (inner.len() as u64 - 1, Some("decompresses to more than")),
            (
                inner.len() as u64 + 5,
                Some("decompresses to 31 bytes, declares 36"),
            ),
            (3 << 30, Some("more than this reader's limit")),
        ] {
            let body = chunk(declared, "zstd", &z);
            let f = chunk_fields(&body).unwrap();
            match (chunk_data(&f, &mut out), says) {
                (Ok(d), None) => assert_eq!(d, inner.as_slice()),
                (Err(e), Some(says)) => assert!(e.contains(says), "{declared}: {e}"),
                (r, _) => panic!("{declared}: {r:?}"),
            }
            // Never more memory than the real data (plus the reader's slack).
            assert!(out.capacity() < 1 << 16, "{}", out.capacity());
        }
        let body = chunk(inner.len() as u64, "", &inner);
        let f = chunk_fields(&body).unwrap();
        assert_eq!(chunk_data(&f, &mut out).unwrap(), inner.as_slice());
        let body = chunk(inner.len() as u64, "lz4", &inner);
        let f = chunk_fields(&body).unwrap();
        assert!(chunk_data(&f, &mut out)
            .unwrap_err()
            .contains("`lz4` is not supported"));
        let body = chunk(inner.len() as u64, "zstd", b"not zstd at all");
        let f = chunk_fields(&body).unwrap();
        assert!(chunk_data(&f, &mut out)
            .unwrap_err()
            .contains("does not decompress"));
    }

    #[test]
    fn a_lying_record_inside_a_chunk_is_found_with_its_offsets() {
        let good = record(op::MESSAGE, &[0; 22]);
        let bad = record(op::SCHEMA, &cat(&[&[1, 0], &lying(BIG)]));
        let inner = cat(&[&good, &bad]);
        let z = zstd::bulk::compress(&inner, 3).unwrap();
        let file = cat(&[
            b"\x89MCAP0\r\n",
            &record(op::HEADER, &cat(&[&s(""), &s("t")])),
            &record(op::CHUNK, &chunk(inner.len() as u64, "zstd", &z)),
        ]);
        let e = check_mcap(&file).unwrap_err();
        assert_eq!(
            (e.record, e.offset, e.chunk),
            ("Schema", 31, Some(8 + 9 + 9))
        );
        assert_eq!(
            e.to_string(),
            "Schema record at byte 31 of the chunk at byte 26: the name claims 4000000000 \
             bytes, 0 remain in the record"
        );
        // A record that claims more than the chunk holds.
        let mut cut = record(op::MESSAGE, &[0; 22]);
        cut[1] = 200;
        let z = zstd::bulk::compress(&cut, 3).unwrap();
        let file = cat(&[
            b"\x89MCAP0\r\n",
            &record(op::CHUNK, &chunk(cut.len() as u64, "zstd", &z)),
        ]);
        let e = check_mcap(&file).unwrap_err();
        assert!(
            e.to_string()
                .contains("Message record at byte 0 of the chunk at byte 8: the record claims 200 bytes, 22 remain in the chunk"),
            "{e}"
        );
        // And a top-level record longer than the file.
        let e = check_mcap(&file[..file.len() - 1]).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("Chunk record at byte 8: the record claims"),
            "{e}"
        );
    }
}
