//! θ_mot, M_tb, M_mot from the frames of a bus log, decoded with DBC files
//! ([`crate::dbc`]): what `sbw identify` needs from a CAN bus-logging MDF4
//! file (or a candump / ASC / BLF log) that has no signal channels.
//!
//! **The sampling rule.** One sample per frame of the *drive command*
//! message (the message of the M_mot source: the controller sends it once
//! per control period), at that frame's time. θ_mot and M_tb are the
//! latest values decoded from their messages in the frames up to and
//! including that frame, in the log's time order (equal times: the file's
//! order). Command frames before the first θ_mot and the first M_tb value
//! give no sample (they are counted: [`BusSignals::dropped`]). Times are
//! seconds from the log's first frame.
//!
//! **The sources.** A channel map ([`super::mdf4::ChannelMap`]) names a
//! quantity's source as `MESSAGE.SIGNAL` of the DBC files, with its unit
//! (checked against the DBC's) and its scaling to SI (`factor`, `offset`,
//! applied to the DBC's physical value). Without a map entry the source is
//! the protocol's default ([`Defaults`]) and the DBC's unit is converted to
//! SI: rad, deg, turn/rev → rad; Nm, mNm → Nm. A unit that is not one of
//! those, or none (ODrive's vendor DBC has no units: its defaults state
//! CANSimple's documented turns and Nm), needs a map entry.
//!
//! **Never a silent fit.** Errors name the log and the frame or message:
//! no frame of the log has a message in the DBC files (the first frame's
//! id and length, the DBC files, the log's ids); a source message or signal
//! the DBC files do not have; a frame of a source message whose length is
//! not the message's (DLC mismatch: a wrong DBC); no command frame, or no
//! sample (θ_mot or M_tb never sent). The DBC decode does not check the
//! torque sensor's E2E protection (a DBC does not describe it; `sbw replay`
//! decodes with the codecs, which do).
//!
//! ```
//! use std::time::Duration;
//! use sbw_can::codec::sensowheel::{Command, Feedback};
//! use sbw_can::codec::torque_sensor::{TorqueSample, TorqueSensorConfig, TorqueSensorSender};
//! use sbw_can::log::bus_signals::{self, Defaults};
//! use sbw_can::log::candump::{Entry, Payload};
//!
//! let mut sensor = TorqueSensorSender::new(TorqueSensorConfig::DEFAULT).unwrap();
//! let mut frames = Vec::new();
//! for k in 0..3u64 {
//!     let at = |us: u64, f| Entry {
//!         time: Duration::from_micros(1000 * k + us),
//!         iface: "can0".into(),
//!         payload: Payload::Frame(f),
//!         direction: None,
//!     };
//!     let fb = Feedback { position: 0.1 * k as f64, rate: 0.0, torque: 0.0 };
//!     frames.push(at(100, fb.encode().unwrap()));
//!     let s = TorqueSample { m_tb: 0.5, fault: false, saturated: false };
//!     frames.push(at(200, sensor.encode(&s).unwrap()));
//!     frames.push(at(500, Command::ZERO.encode().unwrap()));
//! }
//! let d = Defaults::sensowheel();
//! let dbcs = d.dbcs();
//! let s = bus_signals::decode("bus.log".as_ref(), &frames, &dbcs, &d, None).unwrap();
//! let (t, theta) = s.log.signal("/measurement", "theta_mot").unwrap();
//! // Seconds from the first frame (at 0.1 ms): the commands at 0.5 ms + k ms.
//! assert_eq!(t.len(), 3);
//! assert!((t[1] - t[0] - 1e-3).abs() < 1e-12 && (t[0] - 0.4e-3).abs() < 1e-12);
//! assert!((theta[2] - 0.2).abs() < 0.009_f64.to_radians());
//! ```

use std::collections::BTreeSet;
use std::path::Path;
use std::time::Duration;

use super::candump::{Entry, Payload};
use super::mdf4::ChannelMap;
use super::read::{Format, LogData, ReadError, Series};
use crate::dbc::{self, Dbc};

/// A quantity's default source: the sbw signal, message and signal names,
/// and the unit to assume when the DBC gives none.
#[derive(Clone, Debug, PartialEq)]
pub struct DefaultSource {
    /// `theta_mot`, `m_tb` or `m_mot`.
    pub quantity: &'static str,
    /// The DBC message.
    pub message: &'static str,
    /// Its signal.
    pub signal: &'static str,
    /// The unit when the DBC's is empty.
    pub assumed_unit: Option<&'static str>,
}

/// The default DBC files and sources of a drive protocol (plus the torque
/// sensor's).
#[derive(Clone, Debug, PartialEq)]
pub struct Defaults {
    /// The embedded DBC files ([`dbc::builtin`] names) and the id offset of
    /// each (ODrive: node N's ids are `N << 5` above the vendor file's).
    pub dbc_files: Vec<(&'static str, u32)>,
    /// θ_mot, M_tb, M_mot.
    pub sources: [DefaultSource; 3],
}

impl Defaults {
    /// SENSO-Wheel: θ_mot = `Feedback.Position` (deg), M_tb =
    /// `TorqueSensor.M_tb` (Nm), M_mot = `Command.Torque` (Nm).
    #[must_use]
    pub fn sensowheel() -> Self {
        Defaults {
            dbc_files: vec![("sensowheel.dbc", 0), ("torque_sensor.dbc", 0)],
            sources: [
                src("theta_mot", "Feedback", "Position", None),
                src("m_tb", "TorqueSensor", "M_tb", None),
                src("m_mot", "Command", "Torque", None),
            ],
        }
    }

    /// ODrive CANSimple, node `node`: θ_mot =
    /// `Get_Encoder_Estimates.Pos_Estimate` (turns: the vendor DBC has no
    /// units), M_tb = `TorqueSensor.M_tb`, M_mot =
    /// `Set_Input_Torque.Input_Torque` (Nm).
    #[must_use]
    pub fn odrive(node: u8) -> Self {
        Defaults {
            dbc_files: vec![
                ("odrive-cansimple.dbc", u32::from(node) << 5),
                ("torque_sensor.dbc", 0),
            ],
            sources: [
                src(
                    "theta_mot",
                    "Get_Encoder_Estimates",
                    "Pos_Estimate",
                    Some("turn"),
                ),
                src("m_tb", "TorqueSensor", "M_tb", None),
                src("m_mot", "Set_Input_Torque", "Input_Torque", Some("Nm")),
            ],
        }
    }

    /// The embedded DBC files, ids moved by their offsets.
    #[must_use]
    pub fn dbcs(&self) -> Vec<Dbc> {
        self.dbc_files
            .iter()
            .filter_map(|(n, off)| dbc::builtin(n).map(|d| d.with_id_offset(*off)))
            .collect()
    }
}

const fn src(
    quantity: &'static str,
    message: &'static str,
    signal: &'static str,
    assumed_unit: Option<&'static str>,
) -> DefaultSource {
    DefaultSource {
        quantity,
        message,
        signal,
        assumed_unit,
    }
}

/// The scale of a unit to SI (rad or Nm), if sbw knows it.
#[must_use]
pub fn si_factor(unit: &str, si: &str) -> Option<f64> {
    let u: String = unit.chars().filter(|c| !c.is_whitespace()).collect();
    match (si, u.as_str()) {
        ("rad", "rad") | ("Nm", "Nm" | "N·m" | "N*m" | "N.m") => Some(1.0),
        ("rad", "deg" | "°") => Some(core::f64::consts::PI / 180.0),
        ("rad", "turn" | "turns" | "rev" | "revs") => Some(core::f64::consts::TAU),
        ("Nm", "mNm" | "mN·m" | "mN*m") => Some(1e-3),
        _ => None,
    }
}

/// The θ_mot, M_tb, M_mot series decoded from a bus log.
#[derive(Clone, Debug, PartialEq)]
pub struct BusSignals {
    /// `/measurement` (`theta_mot`, `m_tb`) and `/command` (`m_mot`) at the
    /// command frames' times; the metadata says where each came from
    /// (`source:theta_mot` …) and its unit (`unit:/measurement.theta_mot`).
    pub log: LogData,
    /// Command frames before the first θ_mot and M_tb value (no sample).
    pub dropped: usize,
}

fn id_text(id: u32, extended: bool) -> String {
    if extended {
        format!("0x{id:08X}")
    } else {
        format!("0x{id:03X}")
    }
}

fn dbc_names(dbcs: &[Dbc]) -> String {
    dbcs.iter()
        .map(|d| d.name.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

/// One resolved source.
struct Source<'a> {
    quantity: &'static str,
    dbc: &'a Dbc,
    message: &'a dbc::Message,
    signal: &'a dbc::Signal,
    /// SI = factor · phys + offset.
    factor: f64,
    offset: f64,
    how: String,
}

/// The message of a log none of whose frames the DBC files describe:
/// `frame 0x211 (8 bytes): no message in a.dbc has this id; ids in the
/// log: 0x200, 0x211` (`first`: the log's first data frame, `ids`: every
/// (extended, id) of the log).
#[must_use]
pub fn unmatched(dbcs: &[Dbc], first: &crate::CanFrame, ids: &BTreeSet<(bool, u32)>) -> String {
    let ids: Vec<String> = ids.iter().map(|(e, i)| id_text(*i, *e)).collect();
    format!(
        "frame {} ({} bytes): no message in {} has this id; ids in the log: {}",
        id_text(first.raw_id(), first.is_extended()),
        first.data().len(),
        dbc_names(dbcs),
        ids.join(", ")
    )
}

/// Check that the DBC files describe the log at all: some data frame's id
/// is a message of theirs. Otherwise the error names the first frame, the
/// DBC files and the log's ids (a wrong DBC).
pub fn check_dbcs_match(path: &Path, frames: &[Entry], dbcs: &[Dbc]) -> Result<(), ReadError> {
    let data: Vec<_> = frames
        .iter()
        .filter_map(|e| match &e.payload {
            Payload::Frame(f) if !f.is_remote_frame() => Some(f),
            _ => None,
        })
        .collect();
    let known = |id: u32, ext: bool| dbcs.iter().any(|d| d.message(id, ext).is_some());
    if data.iter().any(|f| known(f.raw_id(), f.is_extended())) {
        return Ok(());
    }
    let ids: BTreeSet<(bool, u32)> = data.iter().map(|f| (f.is_extended(), f.raw_id())).collect();
    let message = match data.first() {
        Some(f) => unmatched(dbcs, f, &ids),
        None => "no CAN data frames in the log".to_string(),
    };
    Err(ReadError::Bus {
        path: path.to_path_buf(),
        message,
    })
}

/// Decode θ_mot, M_tb, M_mot from `frames` (time order) with `dbcs` by
/// the sampling rule of the module docs; sources from `map` where it names
/// them, else from `defaults`.
pub fn decode(
    path: &Path,
    frames: &[Entry],
    dbcs: &[Dbc],
    defaults: &Defaults,
    map: Option<&ChannelMap>,
) -> Result<BusSignals, ReadError> {
    let err = |message: String| ReadError::Bus {
        path: path.to_path_buf(),
        message,
    };
    check_dbcs_match(path, frames, dbcs)?;
    let mut sources: Vec<Source<'_>> = Vec::new();
    for (d, si) in defaults.sources.iter().zip(["rad", "Nm", "Nm"]) {
        let entry = map.and_then(|m| m.entries.iter().find(|e| e.signal == d.quantity));
        let (msg_name, sig_name) = match entry {
            Some(e) => e.name.split_once('.').ok_or_else(|| {
                err(format!(
                    "channel map {}: {} is `{}`: a bus log needs `MESSAGE.SIGNAL` of the DBC \
                     files ({})",
                    map.map(|m| m.path.display().to_string())
                        .unwrap_or_default(),
                    d.quantity,
                    e.name,
                    dbc_names(dbcs)
                ))
            })?,
            None => (d.message, d.signal),
        };
        let found = dbcs
            .iter()
            .find_map(|db| db.message_named(msg_name).map(|m| (db, m)));
        let Some((db, message)) = found else {
            let all: Vec<&str> = dbcs
                .iter()
                .flat_map(|db| db.messages.iter().map(|m| m.name.as_str()))
                .collect();
            return Err(err(format!(
                "no source of {}: no message {msg_name} in {} (messages: {}){}",
                d.quantity,
                dbc_names(dbcs),
                all.join(", "),
                if entry.is_none() {
                    "; name its MESSAGE.SIGNAL in a channel map"
                } else {
                    ""
                }
            )));
        };
        let Some(signal) = message.signal(sig_name) else {
            let all: Vec<&str> = message.signals.iter().map(|s| s.name.as_str()).collect();
            return Err(err(format!(
                "no source of {}: message {msg_name} ({}) of {} has no signal {sig_name} \
                 (signals: {})",
                d.quantity,
                message.id_text(),
                db.name,
                all.join(", ")
            )));
        };
        let unit = signal.unit.trim();
        let (factor, offset, how) = match entry {
            Some(e) => {
                if let Some(want) = e.unit.as_deref() {
                    if want.trim() != unit {
                        return Err(err(format!(
                            "{msg_name}.{sig_name} ({}) has unit `{unit}` in {}, the channel map \
                             says `{want}`",
                            d.quantity, db.name
                        )));
                    }
                }
                (
                    e.factor,
                    e.offset,
                    format!("channel map: SI = {} · value + {}", e.factor, e.offset),
                )
            }
            None => {
                let u = if unit.is_empty() {
                    d.assumed_unit.unwrap_or_default()
                } else {
                    unit
                };
                let Some(f) = si_factor(u, si) else {
                    return Err(err(format!(
                        "{msg_name}.{sig_name} ({}) in {} has {}: not convertible to {si}; map \
                         it in a channel map with its unit and factor",
                        d.quantity,
                        db.name,
                        if u.is_empty() {
                            "no unit".to_string()
                        } else {
                            format!("unit `{u}`")
                        }
                    )));
                };
                (f, 0.0, format!("{u} → {si}"))
            }
        };
        sources.push(Source {
            quantity: d.quantity,
            dbc: db,
            message,
            signal,
            factor,
            offset,
            how,
        });
    }
    // Decode in time order; sample at each command frame.
    let (mut t, mut theta, mut m_tb, mut m_mot) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut latest: [Option<f64>; 3] = [None; 3];
    let mut commands = 0usize;
    let mut dropped = 0usize;
    let t0 = frames.first().map_or(Duration::ZERO, |e| e.time);
    for e in frames {
        let Payload::Frame(f) = &e.payload else {
            continue;
        };
        if f.is_remote_frame() {
            continue;
        }
        let (id, ext) = (f.raw_id(), f.is_extended());
        let mut is_command = false;
        for (k, s) in sources.iter().enumerate() {
            if s.message.id != id || s.message.extended != ext {
                continue;
            }
            let rel = e.time.saturating_sub(t0).as_secs_f64();
            let values = s.message.decode(f.data()).map_err(|_| {
                err(format!(
                    "frame {} ({} bytes) at t = {rel:.6} s: message {} of {} has {} bytes \
                     (DLC mismatch: a wrong DBC, or a wrong frame)",
                    id_text(id, ext),
                    f.data().len(),
                    s.message.name,
                    s.dbc.name,
                    s.message.size
                ))
            })?;
            let v = values
                .iter()
                .find(|(n, _)| *n == s.signal.name)
                .map_or(f64::NAN, |(_, v)| *v);
            latest[k] = Some(s.factor * v + s.offset);
            if k == 2 {
                is_command = true;
            }
        }
        if is_command {
            commands += 1;
            match latest {
                [Some(th), Some(mt), Some(mm)] => {
                    t.push(e.time.saturating_sub(t0).as_secs_f64());
                    theta.push(th);
                    m_tb.push(mt);
                    m_mot.push(mm);
                }
                _ => dropped += 1,
            }
        }
    }
    let name = |s: &Source<'_>| {
        format!(
            "{}.{} ({})",
            s.message.name,
            s.signal.name,
            s.message.id_text()
        )
    };
    if commands == 0 {
        let ids: BTreeSet<(bool, u32)> = frames
            .iter()
            .filter_map(|e| e.frame().map(|f| (f.is_extended(), f.raw_id())))
            .collect();
        let ids: Vec<String> = ids.iter().map(|(e, i)| id_text(*i, *e)).collect();
        return Err(err(format!(
            "no frame of the drive command {} of {}, the sampling clock of a bus log (one \
             sample per command frame); ids in the log: {} (another node id or protocol?)",
            name(&sources[2]),
            sources[2].dbc.name,
            ids.join(", ")
        )));
    }
    if t.is_empty() {
        let missing: Vec<String> = sources[..2]
            .iter()
            .zip(&latest[..2])
            .filter(|(_, l)| l.is_none())
            .map(|(s, _)| format!("{} from {}", s.quantity, name(s)))
            .collect();
        return Err(err(format!(
            "{commands} command frames, but no value of {} in the log",
            missing.join(" or ")
        )));
    }
    let mut metadata = std::collections::BTreeMap::new();
    for s in &sources {
        metadata.insert(
            format!("source:{}", s.quantity),
            format!("{} of {}, {}", name(s), s.dbc.name, s.how),
        );
    }
    metadata.insert("unit:/measurement.theta_mot".into(), "rad".into());
    metadata.insert("unit:/measurement.m_tb".into(), "Nm".into());
    metadata.insert("unit:/command.m_mot".into(), "Nm".into());
    Ok(BusSignals {
        log: LogData {
            path: path.to_path_buf(),
            format: Format::Mdf4,
            metadata,
            topics: vec![
                Series {
                    topic: "/measurement".into(),
                    fields: vec!["theta_mot".into(), "m_tb".into()],
                    t: t.clone(),
                    values: vec![theta, m_tb],
                },
                Series {
                    topic: "/command".into(),
                    fields: vec!["m_mot".into()],
                    t,
                    values: vec![m_mot],
                },
            ],
        },
        dropped,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codec::sensowheel::{Command, Feedback};
    use crate::log::mdf4::MapEntry;
    use crate::CanFrame;

    fn at(us: u64, f: CanFrame) -> Entry {
        Entry {
            time: Duration::from_micros(us),
            iface: "can0".into(),
            payload: Payload::Frame(f),
            direction: None,
        }
    }

    fn sensor(m: f64, counter: u8) -> CanFrame {
        crate::codec::torque_sensor::TorqueSample {
            m_tb: m,
            fault: false,
            saturated: false,
        }
        .encode(
            &crate::codec::torque_sensor::TorqueSensorConfig::DEFAULT,
            counter,
        )
        .unwrap()
    }

    fn frames() -> Vec<Entry> {
        let mut v = Vec::new();
        for k in 0..4u64 {
            let fb = Feedback {
                position: 0.01 * k as f64,
                rate: 0.0,
                torque: 0.0,
            };
            v.push(at(1000 * k + 100, fb.encode().unwrap()));
            if k > 0 {
                v.push(at(1000 * k + 200, sensor(0.1 * k as f64, k as u8)));
            }
            let c = Command {
                torque: 0.5,
                ..Command::ZERO
            };
            v.push(at(1000 * k + 500, c.encode().unwrap()));
        }
        v
    }

    #[test]
    fn one_sample_per_command_with_the_latest_values() {
        let d = Defaults::sensowheel();
        let s = decode(Path::new("b.log"), &frames(), &d.dbcs(), &d, None).unwrap();
        // The first command comes before any torque-sensor frame.
        assert_eq!(s.dropped, 1);
        let (t, th) = s.log.signal("/measurement", "theta_mot").unwrap();
        let t0 = 100e-6;
        assert_eq!(t.len(), 3);
        assert!((t[0] - (1.5e-3 - t0)).abs() < 1e-12);
        assert!((th[2] - 0.03).abs() < 0.009f64.to_radians());
        let (_, m) = s.log.signal("/measurement", "m_tb").unwrap();
        assert_eq!(m, &[0.1, 0.2, 0.3]);
        assert_eq!(s.log.signal("/command", "m_mot").unwrap().1, &[0.5; 3]);
    }

    #[test]
    fn a_wrong_dbc_is_an_error_naming_the_frame() {
        let od = Defaults::odrive(0);
        let dbcs = vec![dbc::builtin("odrive-cansimple.dbc").unwrap()];
        let e = decode(Path::new("bus.mf4"), &frames(), &dbcs, &od, None)
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "bus.mf4: frame 0x211 (8 bytes): no message in odrive-cansimple.dbc has this \
             id; ids in the log: 0x0F0, 0x201, 0x211"
        );
        // A DLC mismatch: the DBC's Feedback has 6 bytes.
        let d = Defaults::sensowheel();
        let text = dbc::SENSOWHEEL_DBC
            .replace("BO_ 529 Feedback: 8 WHEEL", "BO_ 529 Feedback: 6 WHEEL")
            .replace(
                "SG_ Torque : 48|16@1- (0.001,0) [-32.768|32.767] \"Nm\" HOST",
                "",
            );
        let dbcs = vec![
            Dbc::parse("short.dbc", &text).unwrap(),
            dbc::builtin("torque_sensor.dbc").unwrap(),
        ];
        let e = decode(Path::new("bus.mf4"), &frames(), &dbcs, &d, None)
            .unwrap_err()
            .to_string();
        assert!(e.contains("frame 0x211 (8 bytes) at t = 0.000000 s: message Feedback of short.dbc has 6 bytes"), "{e}");
        // A map naming a message the DBC files do not have.
        let map = ChannelMap {
            path: "map.toml".into(),
            entries: vec![MapEntry {
                signal: "theta_mot".into(),
                name: "Encoder.Angle".into(),
                unit: None,
                factor: 1.0,
                offset: 0.0,
            }],
        };
        let e = decode(Path::new("bus.mf4"), &frames(), &d.dbcs(), &d, Some(&map))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains(
                "no source of theta_mot: no message Encoder in sensowheel.dbc, torque_sensor.dbc"
            ),
            "{e}"
        );
    }
}
