//! Parameter files (TOML) — host only (`std` feature).
//!
//! The layout uses the snake_case keys of the analysis JSON and of the
//! Python dicts: plant and arm constants at the top level, then
//! `[reference]`, `[gains.torque]`, `[gains.position]`. Every key is
//! required and unknown keys are rejected, so a typo never silently falls
//! back to a default. The values are validated ([`Params::validate`]) after
//! parsing.
//!
//! ```
//! use sbw_core::params::Params;
//! let text = Params::start().to_toml();
//! assert!(text.contains("j_mot = 0.0045"));
//! let back = Params::from_toml(&text).unwrap();
//! assert_eq!(back, Params::start());
//! let err = Params::from_toml(&text.replace("j_mot", "j_motor")).unwrap_err();
//! assert!(err.to_string().contains("j_motor"), "{err}");
//! ```

use std::fmt;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::{
    ArmParams, FeedbackFilter, Gains, ParamError, Params, PlantParams, PositionGains,
    ReferenceParams, TorqueGains,
};

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileReference {
    num: [f64; 3],
    den: [f64; 5],
    omega_f: f64,
    d_f: f64,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileTorque {
    kp: f64,
    ki: f64,
    /// `[gains.torque.filter]`, optional: absent is the paper's plain PI.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    filter: Option<FileFilter>,
}

/// `[gains.torque.filter]`: `kind = "lowpass"` with `omega`, `zeta`, or
/// `kind = "notch"` with `omega`, `zeta_z`, `zeta_p`
/// ([`FeedbackFilter`]). A key of the other kind is an error.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileFilter {
    kind: String,
    omega: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    zeta: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    zeta_z: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    zeta_p: Option<f64>,
}

impl From<&FeedbackFilter> for FileFilter {
    fn from(h: &FeedbackFilter) -> Self {
        let (zeta, zeta_z, zeta_p) = h.zetas();
        FileFilter {
            kind: h.kind().to_string(),
            omega: h.omega(),
            zeta,
            zeta_z,
            zeta_p,
        }
    }
}

impl FileFilter {
    /// The filter, or the message naming what is missing or misplaced.
    fn to_filter(&self) -> Result<FeedbackFilter, String> {
        let key = |name: &str, v: Option<f64>| {
            v.ok_or_else(|| {
                format!(
                    "gains.torque.filter: kind = \"{}\" needs the key `{name}`",
                    self.kind
                )
            })
        };
        let stray = |name: &str, v: Option<f64>| match v {
            Some(_) => Err(format!(
                "gains.torque.filter: `{name}` does not belong to kind = \"{}\"",
                self.kind
            )),
            None => Ok(()),
        };
        match self.kind.as_str() {
            "lowpass" => {
                stray("zeta_z", self.zeta_z)?;
                stray("zeta_p", self.zeta_p)?;
                Ok(FeedbackFilter::LowPass {
                    omega: self.omega,
                    zeta: key("zeta", self.zeta)?,
                })
            }
            "notch" => {
                stray("zeta", self.zeta)?;
                Ok(FeedbackFilter::Notch {
                    omega: self.omega,
                    zeta_z: key("zeta_z", self.zeta_z)?,
                    zeta_p: key("zeta_p", self.zeta_p)?,
                })
            }
            other => Err(format!(
                "gains.torque.filter.kind: unknown kind \"{other}\" (expected \"lowpass\" or \"notch\")"
            )),
        }
    }
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FilePosition {
    kp: f64,
    kd: f64,
    ki: f64,
    kd2: f64,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileGains {
    torque: FileTorque,
    position: FilePosition,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileParams {
    ts: f64,
    j_s: f64,
    b_s: f64,
    c_tb: f64,
    k_tb: f64,
    j_mot: f64,
    b_mot: f64,
    j_arm: f64,
    c_arm: f64,
    k_arm: f64,
    reference: FileReference,
    gains: FileGains,
    /// The runtime-safety section, read by [`super::safety_file`]; the
    /// parameter set itself ignores it.
    #[serde(default, skip_serializing, rename = "safety")]
    _safety: Option<toml::Value>,
}

impl From<&Params> for FileParams {
    fn from(p: &Params) -> Self {
        FileParams {
            ts: p.ts,
            j_s: p.plant.j_s,
            b_s: p.plant.b_s,
            c_tb: p.plant.c_tb,
            k_tb: p.plant.k_tb,
            j_mot: p.plant.j_mot,
            b_mot: p.plant.b_mot,
            j_arm: p.arm.j_arm,
            c_arm: p.arm.c_arm,
            k_arm: p.arm.k_arm,
            reference: FileReference {
                num: p.reference.num,
                den: p.reference.den,
                omega_f: p.reference.omega_f,
                d_f: p.reference.d_f,
            },
            gains: FileGains {
                torque: FileTorque {
                    kp: p.gains.torque.kp,
                    ki: p.gains.torque.ki,
                    filter: p.gains.torque.filter.as_ref().map(FileFilter::from),
                },
                position: FilePosition {
                    kp: p.gains.position.kp,
                    kd: p.gains.position.kd,
                    ki: p.gains.position.ki,
                    kd2: p.gains.position.kd2,
                },
            },
            _safety: None,
        }
    }
}

impl TryFrom<FileParams> for Params {
    type Error = String;
    fn try_from(f: FileParams) -> Result<Self, String> {
        let filter = match &f.gains.torque.filter {
            Some(h) => Some(h.to_filter()?),
            None => None,
        };
        Ok(Params {
            plant: PlantParams {
                j_s: f.j_s,
                b_s: f.b_s,
                c_tb: f.c_tb,
                k_tb: f.k_tb,
                j_mot: f.j_mot,
                b_mot: f.b_mot,
            },
            arm: ArmParams {
                j_arm: f.j_arm,
                c_arm: f.c_arm,
                k_arm: f.k_arm,
            },
            reference: ReferenceParams {
                num: f.reference.num,
                den: f.reference.den,
                omega_f: f.reference.omega_f,
                d_f: f.reference.d_f,
            },
            gains: Gains {
                torque: TorqueGains {
                    kp: f.gains.torque.kp,
                    ki: f.gains.torque.ki,
                    filter,
                },
                position: PositionGains {
                    kp: f.gains.position.kp,
                    kd: f.gains.position.kd,
                    ki: f.gains.position.ki,
                    kd2: f.gains.position.kd2,
                },
            },
            ts: f.ts,
        })
    }
}

/// What went wrong reading a parameter file.
#[derive(Debug)]
pub enum ParamsFileError {
    /// The file could not be read or written.
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// Not valid TOML, a missing or unknown key, or a wrong type. The
    /// message names the key and the line.
    Parse {
        /// The file (`<string>` when parsed from memory).
        path: PathBuf,
        /// toml's message.
        message: String,
    },
    /// Parsed, but a value is invalid.
    Invalid {
        /// The file.
        path: PathBuf,
        /// The rejected field and reason.
        error: ParamError,
    },
}

impl fmt::Display for ParamsFileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ParamsFileError::Io { path, source } => {
                write!(
                    f,
                    "{}: cannot access parameter file: {source}",
                    path.display()
                )
            }
            ParamsFileError::Parse { path, message } => {
                write!(
                    f,
                    "{}: invalid parameter file: {}",
                    path.display(),
                    message.trim_end()
                )
            }
            ParamsFileError::Invalid { path, error } => write!(f, "{}: {error}", path.display()),
        }
    }
}

impl std::error::Error for ParamsFileError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            ParamsFileError::Io { source, .. } => Some(source),
            ParamsFileError::Invalid { error, .. } => Some(error),
            ParamsFileError::Parse { .. } => None,
        }
    }
}

fn parse(text: &str, path: &Path) -> Result<Params, ParamsFileError> {
    let file: FileParams = toml::from_str(text).map_err(|e| ParamsFileError::Parse {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    let p = Params::try_from(file).map_err(|message| ParamsFileError::Parse {
        path: path.to_path_buf(),
        message,
    })?;
    p.validate().map_err(|error| ParamsFileError::Invalid {
        path: path.to_path_buf(),
        error,
    })?;
    Ok(p)
}

impl Params {
    /// Parse and validate a TOML parameter set.
    pub fn from_toml(text: &str) -> Result<Self, ParamsFileError> {
        parse(text, Path::new("<string>"))
    }

    /// Read, parse and validate a TOML parameter file.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, ParamsFileError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| ParamsFileError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        parse(&text, path)
    }

    /// The TOML text of this parameter set (shortest round-trip floats).
    #[must_use]
    pub fn to_toml(&self) -> String {
        // Serialising plain structs of f64 into TOML cannot fail; keep the
        // message for the impossible case rather than panicking.
        toml::to_string(&FileParams::from(self))
            .unwrap_or_else(|e| format!("# cannot serialise parameters: {e}\n"))
    }

    /// Write the TOML text to `path`.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<(), ParamsFileError> {
        let path = path.as_ref();
        std::fs::write(path, self.to_toml()).map_err(|source| ParamsFileError::Io {
            path: path.to_path_buf(),
            source,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn missing_key_is_named() {
        let text = Params::start().to_toml();
        let without: String = text
            .lines()
            .filter(|l| !l.starts_with("c_tb"))
            .map(|l| format!("{l}\n"))
            .collect();
        let e = Params::from_toml(&without).unwrap_err().to_string();
        assert!(e.contains("missing field `c_tb`"), "{e}");
    }

    #[test]
    fn invalid_value_names_field_and_file() {
        let dir = std::env::temp_dir().join(format!("sbw-params-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("bad.toml");
        let mut p = Params::start();
        p.plant.j_mot = -1.0;
        p.save(&path).unwrap();
        let e = Params::load(&path).unwrap_err();
        assert!(matches!(
            e,
            ParamsFileError::Invalid {
                error: ParamError::NotPositive { field: "j_mot" },
                ..
            }
        ));
        assert!(e.to_string().contains("bad.toml"), "{e}");
        let missing = Params::load(dir.join("nope.toml")).unwrap_err();
        assert!(matches!(missing, ParamsFileError::Io { .. }));
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn feedback_filter_round_trips_and_bad_tables_are_named() {
        let mut p = Params::start();
        assert!(!p.to_toml().contains("filter"), "absent means the plain PI");
        for h in [
            FeedbackFilter::LowPass {
                omega: 300.0,
                zeta: 0.7,
            },
            FeedbackFilter::Notch {
                omega: 430.0,
                zeta_z: 0.05,
                zeta_p: 0.5,
            },
        ] {
            p.gains.torque.filter = Some(h);
            let text = p.to_toml();
            assert!(text.contains("[gains.torque.filter]"), "{text}");
            assert_eq!(Params::from_toml(&text).unwrap(), p);
        }
        let text = p.to_toml();
        let cases = [
            (text.replace("zeta_p = 0.5\n", ""), "needs the key `zeta_p`"),
            (
                text.replace("\"notch\"", "\"bandstop\""),
                "unknown kind \"bandstop\"",
            ),
            (
                text.replace("\"notch\"", "\"lowpass\""),
                "`zeta_z` does not belong to kind = \"lowpass\"",
            ),
            (text.replace("zeta_p = 0.5", "zeta_q = 0.5"), "zeta_q"),
            (
                text.replace("omega = 430.0", "omega = 3500.0"),
                "gains.torque.filter.omega` is at or above the Nyquist",
            ),
            (
                text.replace("zeta_p = 0.5", "zeta_p = -0.5"),
                "gains.torque.filter.zeta_p` must be > 0",
            ),
        ];
        for (bad, want) in cases {
            let e = Params::from_toml(&bad).unwrap_err().to_string();
            assert!(e.contains(want), "{want}: {e}");
        }
    }

    #[test]
    fn wrong_type_is_a_parse_error() {
        let text = Params::start()
            .to_toml()
            .replace("ts = 0.001", "ts = \"fast\"");
        assert!(matches!(
            Params::from_toml(&text),
            Err(ParamsFileError::Parse { .. })
        ));
    }
}
