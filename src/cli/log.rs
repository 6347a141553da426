//! `sbw log`: tools for log files. `sbw log recover FILE` rewrites an MCAP
//! log whose writer never finished (killed with `kill -9`, crashed, disk
//! full) as a complete file the seeking readers accept, keeping every
//! complete record (see `sbw::can::log::recover`).

use std::path::{Path, PathBuf};

use clap::Subcommand;
use sbw::can::log::recover::{self, End};

use super::Error;

/// `sbw log …`
#[derive(Subcommand)]
pub enum LogCommand {
    /// Rewrite a cut-off MCAP log (no summary, maybe half a record at its
    /// end) as a complete file; prints the messages kept per channel and
    /// the bytes dropped.
    Recover {
        /// The damaged MCAP file (read front to back, never changed).
        file: PathBuf,
        /// The complete file to write (default: FILE with the extension
        /// `.recovered.mcap`).
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

/// `run.mcap` → `run.recovered.mcap`.
#[must_use]
pub fn default_output(file: &Path) -> PathBuf {
    file.with_extension("recovered.mcap")
}

/// Run a `log` subcommand.
pub fn run(c: &LogCommand) -> Result<(), Error> {
    match c {
        LogCommand::Recover { file, out } => {
            let out = out.clone().unwrap_or_else(|| default_output(file));
            let r = recover::recover(file, &out)?;
            println!("{}: {r}", file.display());
            if let End::Damaged(e) = &r.end {
                eprintln!(
                    "warning: {}: stopped at a damaged record ({e}); the {} bytes from there on were dropped",
                    file.display(),
                    r.dropped_bytes()
                );
            }
            if r.messages() == 0 {
                eprintln!("warning: {}: no messages recovered", file.display());
            }
            println!("wrote {}", out.display());
            Ok(())
        }
    }
}
