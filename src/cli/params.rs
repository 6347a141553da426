//! `sbw params`: show, check and write parameter sets.

use std::path::PathBuf;

use clap::Subcommand;

use super::{load_params, Error};

/// `sbw params …`
#[derive(Subcommand)]
pub enum ParamsCommand {
    /// Print a parameter set as TOML (a preset by default), with its
    /// runtime-safety section (`[safety]`: the file's, else the defaults).
    Show {
        /// Built-in preset name.
        #[arg(long)]
        preset: Option<String>,
        /// Parameter file (TOML).
        #[arg(long)]
        params: Option<PathBuf>,
    },
    /// Parse and validate a parameter file.
    Check {
        /// Parameter file (TOML).
        file: PathBuf,
    },
    /// List the built-in presets.
    List,
}

/// Run a `params` subcommand.
pub fn run(cmd: &ParamsCommand) -> Result<(), Error> {
    match cmd {
        ParamsCommand::Show { preset, params } => {
            let p = load_params(params.as_deref(), preset.as_deref())?;
            let safety = super::preflight::safety(params.as_deref(), p.ts)?;
            print!(
                "{}\n{}",
                p.to_toml(),
                sbw::core::params::safety_file::safety_to_toml(&safety)
            );
        }
        ParamsCommand::Check { file } => {
            let p = load_params(Some(file), None)?;
            // The optional `[safety]` section too.
            let _ = super::preflight::safety(Some(file), p.ts)?;
            println!("{}: ok", file.display());
        }
        ParamsCommand::List => {
            for name in sbw::core::params::PRESETS {
                println!("{name}");
            }
        }
    }
    Ok(())
}
