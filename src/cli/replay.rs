//! `sbw replay FILE`: decode a bus log (`candump -L` `.log`, Vector
//! `.asc` or `.blf`, by extension: [`sbw::can::log::canlog`]; or the CAN
//! bus-logging groups of an MDF4 file, [`sbw::can::log::mdf4`]) with the
//! same codecs the runtime uses, summarise it, and optionally write the
//! decoded signals. The frames of an MDF4 file take exactly the path of a
//! candump/ASC/BLF log's (same summary, same `--out` rows, `--frames`
//! conversion); their position is `data group G, record R` and the `line`
//! column their index from 1 in time order. An MDF4 file without
//! bus-logging groups has its signals summarised instead.
//!
//! `--dbc FILE` (repeatable) decodes with those DBC files
//! ([`sbw::can::dbc`]) instead of the codecs: `message` and `signal` are
//! the DBC's names, values in the DBC's units, an id the files do not have
//! is an unknown id, a frame whose length is not its message's is a decode
//! error; a log none of whose frames the files describe is an error naming
//! the first frame, the files and the log's ids (a wrong DBC).
//!
//! Every frame is accounted for: decoded, a decode error (counted per id,
//! the first one quoted with its line or byte offset), an unknown id
//! (counted and listed), or a bus error frame; records that are not CAN
//! frames (ASC statistics, BLF markers) are counted as skipped. A line or
//! object that cannot be read stops the replay with its line number or
//! byte offset: a log that cannot be read completely is not summarised as
//! if it were.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::PathBuf;
use std::time::{Duration, SystemTime};

use clap::Args;
use sbw::can::codec::odrive::{self, NodeId};
use sbw::can::codec::sensowheel::{self, Mode};
use sbw::can::codec::torque_sensor::{TorqueSensorConfig, TorqueSensorReceiver};
use sbw::can::dbc::Dbc;
use sbw::can::driver::DriveKind;
use sbw::can::e2e::E2eStatus;
use sbw::can::log::candump::{Entry, Payload};
use sbw::can::log::canlog::{CanLogReader, CanLogWriter, Position};
use sbw::can::log::mdf4::BusFrame;
use sbw::can::{CanFrame, DecodeError};

use super::run::motor_parser;
use super::Error;

/// Arguments of `sbw replay`.
#[derive(Args, Debug)]
pub struct ReplayArgs {
    /// The bus log to decode: `candump -L` (`.log`), Vector ASC (`.asc`),
    /// Vector BLF (`.blf`), or an MDF4 file (`.mf4`) with CAN bus logging
    /// (decoded like the others); an MDF4 measurement of signals is
    /// summarised.
    pub file: PathBuf,
    /// The drive protocol on the bus.
    #[arg(
        long,
        value_parser = motor_parser([
            "SENSO-Wheel normal mode (0x200, 0x201, 0x210, 0x211)",
            "ODrive CANSimple (node id from --node-id)",
        ]),
        default_value = "sensowheel"
    )]
    pub motor: DriveKind,
    /// The ODrive's node id (0..=63; --motor odrive only, default 0).
    #[arg(long)]
    pub node_id: Option<u8>,
    /// Write the decoded signals as CSV rows `t,line,id,message,signal,value`
    /// (t in seconds from the first frame; SI units; `line` is the line of
    /// a text log, the frame's index from 1 in a BLF file).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Also write every frame read (and every error frame) to a bus log in
    /// the format of its extension: `.log`, `.asc` or `.blf`; a
    /// conversion, e.g. a CANalyzer BLF to candump for can-utils.
    #[arg(long, value_name = "FILE.{log,asc,blf}")]
    pub frames: Option<PathBuf>,
    /// Channel map (TOML) of an MDF4 file's theta_mot, m_tb, m_mot (as
    /// for `sbw identify --channel-map`).
    #[arg(long, value_name = "FILE.toml")]
    pub channel_map: Option<PathBuf>,
    /// Decode with this DBC file instead of sbw's codecs (repeatable; the
    /// rows carry the DBC's message and signal names and units).
    #[arg(long, value_name = "FILE.dbc")]
    pub dbc: Vec<PathBuf>,
}

/// Where the frames come from: a bus log, or the bus-logging groups of an
/// MDF4 file (already read, in time order).
enum Input {
    Log(CanLogReader),
    Mdf4(std::vec::IntoIter<BusFrame>),
}

impl Iterator for Input {
    type Item = Result<(Position, Entry), String>;

    fn next(&mut self) -> Option<Self::Item> {
        match self {
            Input::Log(r) => r.next().map(|x| x.map_err(|e| e.to_string())),
            Input::Mdf4(it) => it.next().map(|f| {
                Ok((
                    Position::Record {
                        group: f.group,
                        record: f.record,
                    },
                    f.entry,
                ))
            }),
        }
    }
}

impl Input {
    fn skipped(&self) -> (u64, Option<String>) {
        match self {
            Input::Log(r) => r.skipped(),
            Input::Mdf4(_) => (0, None),
        }
    }

    fn format_name(&self) -> &'static str {
        match self {
            Input::Log(r) => r.format().name(),
            Input::Mdf4(_) => "MDF4",
        }
    }
}

/// `sbw replay FILE.mf4`: an MDF4 measurement holds signals, not frames:
/// summarise every channel group (samples, span, each channel's unit and
/// range) and, with `--out`, write the rows `t,line,id,message,signal,value`
/// (`line`: the sample's index from 1 in its group, `id` empty, `message`:
/// the group's topic).
fn replay_mdf4(args: &ReplayArgs) -> Result<(), Error> {
    if args.frames.is_some() {
        return Err(format!(
            "{}: an MDF4 file holds signals: --frames applies to bus logs",
            args.file.display()
        )
        .into());
    }
    let map = args
        .channel_map
        .as_deref()
        .map(super::identify::load_channel_map)
        .transpose()?;
    let log = sbw::can::log::read::read_with_map(&args.file, map.as_ref())?;
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "{}: MDF4, {} channel groups",
        args.file.display(),
        log.topics.len()
    )?;
    let mut rows = 0u64;
    let mut csv = match &args.out {
        Some(p) => {
            let f = File::create(p).map_err(|e| format!("{}: cannot create: {e}", p.display()))?;
            let mut w = BufWriter::new(f);
            writeln!(w, "t,line,id,message,signal,value")?;
            Some((p.as_path(), w))
        }
        None => None,
    };
    for s in &log.topics {
        let span = match (s.t.first(), s.t.last()) {
            (Some(a), Some(b)) => format!("{a:.6} .. {b:.6} s"),
            _ => "empty".to_string(),
        };
        writeln!(out, "{}: {} samples, {span}", s.topic, s.t.len())?;
        for (name, v) in s.fields.iter().zip(&s.values) {
            let unit = log
                .metadata
                .get(&format!("unit:{}.{name}", s.topic))
                .map_or("(no unit)", String::as_str);
            let finite = v.iter().filter(|x| x.is_finite());
            let lo = finite.clone().fold(f64::INFINITY, |a, &b| a.min(b));
            let hi = finite.fold(f64::NEG_INFINITY, |a, &b| a.max(b));
            let nan = v.iter().filter(|x| !x.is_finite()).count();
            writeln!(
                out,
                "  {name:<32} {unit:<10} min {lo:.6e}  max {hi:.6e}  non-finite {nan}"
            )?;
        }
        if let Some((path, w)) = &mut csv {
            let t0 = log
                .topics
                .iter()
                .filter_map(|s| s.t.first())
                .fold(f64::INFINITY, |a, &b| a.min(b));
            for (i, t) in s.t.iter().enumerate() {
                for (name, v) in s.fields.iter().zip(&s.values) {
                    writeln!(w, "{:.6},{},,{},{name},{:?}", t - t0, i + 1, s.topic, v[i])
                        .map_err(|e| format!("{}: {e}", path.display()))?;
                    rows += 1;
                }
            }
        }
    }
    if let Some((path, mut w)) = csv {
        w.flush().map_err(|e| format!("{}: {e}", path.display()))?;
        writeln!(out, "wrote {rows} signal rows to {}", path.display())?;
    }
    Ok(())
}

/// One decoded message: its name and (signal, value) pairs.
struct Decoded {
    message: String,
    signals: Vec<(String, f64)>,
}

fn flag(b: bool) -> f64 {
    if b {
        1.0
    } else {
        0.0
    }
}

/// What a frame is, by id, before decoding.
enum Kind {
    Known(&'static str),
    /// Message `.1` of DBC file `.0`.
    Dbc(usize, usize),
    Unknown,
}

struct Decoder {
    motor: DriveKind,
    node: NodeId,
    sensor: TorqueSensorReceiver,
    sensor_id: u32,
    e2e: BTreeMap<&'static str, u64>,
    /// `--dbc`: decode with these instead of the codecs.
    dbcs: Vec<Dbc>,
}

impl Decoder {
    fn kind(&self, f: &CanFrame) -> Kind {
        if !self.dbcs.is_empty() {
            for (di, d) in self.dbcs.iter().enumerate() {
                if let Some(mi) = d
                    .messages
                    .iter()
                    .position(|m| m.id == f.raw_id() && m.extended == f.is_extended())
                {
                    return Kind::Dbc(di, mi);
                }
            }
            return Kind::Unknown;
        }
        if f.is_extended() {
            return Kind::Unknown;
        }
        let id = f.raw_id();
        if id == self.sensor_id {
            return Kind::Known("torque_sensor");
        }
        match self.motor {
            DriveKind::SensoWheel => match u16::try_from(id).unwrap_or(u16::MAX) {
                sensowheel::CONTROL_ID => Kind::Known("sensowheel.control"),
                sensowheel::COMMAND_ID => Kind::Known("sensowheel.command"),
                sensowheel::STATUS_ID => Kind::Known("sensowheel.status"),
                sensowheel::FEEDBACK_ID => Kind::Known("sensowheel.feedback"),
                _ => Kind::Unknown,
            },
            DriveKind::ODrive => match odrive::split_id(id) {
                Some((node, cmd)) if node == self.node => match cmd {
                    odrive::cmd::HEARTBEAT => Kind::Known("odrive.heartbeat"),
                    odrive::cmd::SET_AXIS_STATE => Kind::Known("odrive.set_axis_state"),
                    odrive::cmd::GET_ENCODER_ESTIMATES if f.is_remote_frame() => {
                        Kind::Known("odrive.encoder_estimates_request")
                    }
                    odrive::cmd::GET_ENCODER_ESTIMATES => Kind::Known("odrive.encoder_estimates"),
                    odrive::cmd::SET_CONTROLLER_MODE => Kind::Known("odrive.set_controller_mode"),
                    odrive::cmd::SET_INPUT_TORQUE => Kind::Known("odrive.set_input_torque"),
                    _ => Kind::Unknown,
                },
                _ => Kind::Unknown,
            },
        }
    }

    /// The name of a known frame's message.
    fn name(&self, kind: &Kind, f: &CanFrame) -> Option<String> {
        match kind {
            Kind::Known(m) => Some((*m).to_string()),
            Kind::Dbc(d, m) => {
                let name = &self.dbcs[*d].messages[*m].name;
                Some(if f.is_remote_frame() {
                    format!("{name} (remote)")
                } else {
                    name.clone()
                })
            }
            Kind::Unknown => None,
        }
    }

    /// Decode with DBC file `d`'s message `m` (a remote frame: no values).
    fn decode_dbc(&self, d: usize, m: usize, f: &CanFrame) -> Result<Decoded, String> {
        let (dbc, msg) = (&self.dbcs[d], &self.dbcs[d].messages[m]);
        let message = self.name(&Kind::Dbc(d, m), f).unwrap_or_default();
        if f.is_remote_frame() {
            return Ok(Decoded {
                message,
                signals: Vec::new(),
            });
        }
        let values = msg
            .decode(f.data())
            .map_err(|e| format!("{e} ({} line {}: {})", dbc.name, msg.line, msg.name))?;
        Ok(Decoded {
            message,
            signals: values
                .into_iter()
                .map(|(n, v)| (n.to_string(), v))
                .collect(),
        })
    }

    fn decode(&mut self, message: &'static str, f: &CanFrame) -> Result<Decoded, String> {
        let e = |e: DecodeError| e.to_string();
        let n = self.node;
        let signals: Vec<(&'static str, f64)> = match message {
            "torque_sensor" => {
                let r = self.sensor.receive(Some(f));
                let status = match r.status {
                    E2eStatus::Ok => "ok",
                    E2eStatus::Repeated => "repeated",
                    E2eStatus::WrongSequence => "wrong sequence",
                    E2eStatus::Error => "error",
                    E2eStatus::NoData => "no data",
                };
                *self.e2e.entry(status).or_default() += 1;
                match r.sample {
                    Some(Ok(s)) => vec![
                        ("m_tb", s.m_tb),
                        ("fault", flag(s.fault)),
                        ("saturated", flag(s.saturated)),
                        ("counter_delta", f64::from(r.delta)),
                    ],
                    Some(Err(err)) => return Err(e(err)),
                    // Intact but stale or out of sequence, or corrupted: the
                    // E2E tally reports it; no value is offered.
                    None if r.status == E2eStatus::Error => {
                        return Err("E2E check failed (CRC, Data ID, length or counter)".into())
                    }
                    None => Vec::new(),
                }
            }
            "sensowheel.control" => {
                let c = sensowheel::Control::decode_frame(f).map_err(e)?;
                vec![
                    ("transition", f64::from(c.transition.raw())),
                    ("end_stop", c.end_stop),
                    ("torque_limit", c.torque_limit),
                    ("torque_limit_beyond", c.torque_limit_beyond),
                    ("can_watchdog_off", flag(c.can_watchdog_off)),
                ]
            }
            "sensowheel.command" => {
                let c = sensowheel::Command::decode_frame(f).map_err(e)?;
                vec![
                    ("torque", c.torque),
                    ("friction", c.friction),
                    ("damping", c.damping),
                    ("stiffness", c.stiffness),
                ]
            }
            "sensowheel.status" => {
                let s = sensowheel::Status::decode_frame(f).map_err(e)?;
                let mode = match s.mode {
                    Mode::Normal => 1,
                    Mode::Other(m) => m,
                };
                vec![
                    ("state", f64::from(s.state.raw())),
                    ("mode", f64::from(mode)),
                    ("can_watchdog_off", flag(s.can_watchdog_off)),
                    ("errors", f64::from(s.errors.bits())),
                ]
            }
            "sensowheel.feedback" => {
                let fb = sensowheel::Feedback::decode_frame(f).map_err(e)?;
                vec![
                    ("position", fb.position),
                    ("rate", fb.rate),
                    ("torque", fb.torque),
                ]
            }
            "odrive.heartbeat" => {
                let h = odrive::Heartbeat::decode_frame(n, f).map_err(e)?;
                vec![
                    ("axis_error", f64::from(h.axis_error.bits())),
                    ("axis_state", f64::from(h.axis_state.raw())),
                ]
            }
            "odrive.set_axis_state" => {
                let s = odrive::SetAxisState::decode_frame(n, f).map_err(e)?;
                vec![("requested_state", f64::from(s.requested.raw()))]
            }
            "odrive.encoder_estimates_request" => Vec::new(),
            "odrive.encoder_estimates" => {
                let x = odrive::EncoderEstimates::decode_frame(n, f).map_err(e)?;
                vec![("position", x.position), ("velocity", x.velocity)]
            }
            "odrive.set_controller_mode" => {
                let m = odrive::SetControllerMode::decode_frame(n, f).map_err(e)?;
                vec![
                    ("control_mode", f64::from(m.control_mode.raw())),
                    ("input_mode", f64::from(m.input_mode.raw())),
                ]
            }
            "odrive.set_input_torque" => {
                let t = odrive::SetInputTorque::decode_frame(n, f).map_err(e)?;
                vec![("torque", t.torque)]
            }
            other => return Err(format!("no decoder for {other}")),
        };
        Ok(Decoded {
            message: message.to_string(),
            signals: signals
                .into_iter()
                .map(|(n, v)| (n.to_string(), v))
                .collect(),
        })
    }
}

#[derive(Default)]
struct IdStats {
    message: Option<String>,
    frames: u64,
    errors: u64,
    first_error: Option<(Position, String)>,
}

fn id_text(f: &CanFrame) -> String {
    if f.is_extended() {
        format!("0x{:08X}", f.raw_id())
    } else {
        format!("0x{:03X}", f.raw_id())
    }
}

fn secs(d: Duration) -> String {
    format!("{}.{:06}", d.as_secs(), d.subsec_micros())
}

/// Run `sbw replay`.
pub fn run(args: &ReplayArgs) -> Result<(), Error> {
    // The signal groups of an MDF4 file that also holds bus logging
    // (`sbw run --out x.mf4`): listed after the frames.
    let mut beside: Vec<(String, usize)> = Vec::new();
    let mut input = if args
        .file
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("mf4"))
    {
        let bytes = std::fs::read(&args.file)
            .map_err(|e| format!("{}: cannot read: {e}", args.file.display()))?;
        let (signals, frames) = sbw::can::log::mdf4::read_mdf4_with_frames(&args.file, &bytes)?;
        beside = signals
            .topics
            .iter()
            .map(|s| (s.topic.clone(), s.t.len()))
            .collect();
        if frames.is_empty() {
            if !args.dbc.is_empty() {
                return Err(format!(
                    "{}: no CAN bus logging in this MDF4 file: --dbc applies to frames",
                    args.file.display()
                )
                .into());
            }
            return replay_mdf4(args);
        }
        if args.channel_map.is_some() {
            return Err(format!(
                "{}: CAN bus logging: --channel-map applies to MDF4 signals",
                args.file.display()
            )
            .into());
        }
        Input::Mdf4(frames.into_iter())
    } else {
        if args.channel_map.is_some() {
            return Err("--channel-map applies to MDF4 (.mf4) files".into());
        }
        Input::Log(CanLogReader::open(&args.file).map_err(|e| e.to_string())?)
    };
    let dbcs = args
        .dbc
        .iter()
        .map(|p| Dbc::read(p))
        .collect::<Result<Vec<_>, _>>()?;
    let node_raw = match (args.motor, args.node_id) {
        (DriveKind::SensoWheel, Some(_)) => {
            return Err("--node-id applies to --motor odrive only".into())
        }
        (_, n) => n.unwrap_or(0),
    };
    let node = NodeId::new(node_raw)
        .ok_or_else(|| format!("--node-id {node_raw} outside 0..={}", NodeId::MAX))?;
    let sensor_cfg = TorqueSensorConfig::DEFAULT;
    let mut decoder = Decoder {
        motor: args.motor,
        node,
        sensor: TorqueSensorReceiver::new(sensor_cfg).map_err(|e| e.to_string())?,
        sensor_id: u32::from(sensor_cfg.id.as_raw()),
        e2e: BTreeMap::new(),
        dbcs,
    };
    let mut first_frame: Option<CanFrame> = None;
    let mut csv = match &args.out {
        Some(p) => {
            let f = File::create(p).map_err(|e| format!("{}: cannot create: {e}", p.display()))?;
            let mut w = BufWriter::new(f);
            writeln!(w, "t,line,id,message,signal,value")?;
            Some((p.as_path(), w))
        }
        None => None,
    };

    // Keyed by (extended, id, remote): an RTR and the data frame answering
    // it share an id but are different messages.
    let mut by_id: BTreeMap<(bool, u32, bool), IdStats> = BTreeMap::new();
    let mut ifaces: BTreeMap<String, u64> = BTreeMap::new();
    let (mut frames, mut error_frames, mut decode_errors, mut rows) = (0u64, 0u64, 0u64, 0u64);
    let mut span: Option<(Duration, Duration)> = None;
    let mut frames_out: Option<(CanLogWriter, Duration)> = None;
    let mut index = 0usize;
    for item in input.by_ref() {
        let (pos, entry) = item?;
        index += 1;
        if let Some(path) = &args.frames {
            if frames_out.is_none() {
                // A log of wall-clock times (after 1990) keeps its date as
                // the written log's origin; any other counts from 0.
                let origin = if entry.time >= Duration::from_secs(631_152_000) {
                    entry.time
                } else {
                    Duration::ZERO
                };
                let wall = (origin > Duration::ZERO).then(|| SystemTime::UNIX_EPOCH + origin);
                let iface = if entry.iface.chars().all(|c| c.is_ascii_digit()) {
                    // A Vector channel (1-based) as a SocketCAN name.
                    format!(
                        "can{}",
                        entry.iface.parse::<u32>().unwrap_or(1).saturating_sub(1)
                    )
                } else {
                    entry.iface.clone()
                };
                let w = CanLogWriter::create(path, &iface, wall).map_err(|e| e.to_string())?;
                frames_out = Some((w, origin));
            }
            if let Some((w, origin)) = &mut frames_out {
                w.write_entry(entry.time.saturating_sub(*origin), &entry)
                    .map_err(|e| e.to_string())?;
            }
        }
        let line = match pos {
            Position::Line(l) => l,
            Position::Offset(_) | Position::Record { .. } => index,
        };
        *ifaces.entry(entry.iface.clone()).or_default() += 1;
        let t = entry.time;
        span = Some(match span {
            None => (t, t),
            Some((a, b)) => (a.min(t), b.max(t)),
        });
        let f = match entry.payload {
            Payload::Frame(f) => f,
            Payload::ErrorFrame { .. } => {
                error_frames += 1;
                continue;
            }
        };
        frames += 1;
        if first_frame.is_none() && !f.is_remote_frame() {
            first_frame = Some(f);
        }
        let stats = by_id
            .entry((f.is_extended(), f.raw_id(), f.is_remote_frame()))
            .or_default();
        stats.frames += 1;
        let kind = decoder.kind(&f);
        let Some(name) = decoder.name(&kind, &f) else {
            continue;
        };
        stats.message = Some(name);
        let decoded = match kind {
            Kind::Known(message) => decoder.decode(message, &f),
            Kind::Dbc(d, m) => decoder.decode_dbc(d, m, &f),
            Kind::Unknown => continue,
        };
        match decoded {
            Ok(d) => {
                if let Some((path, w)) = &mut csv {
                    let t0 = span.map(|s| s.0).unwrap_or(t);
                    let rel = t.saturating_sub(t0).as_secs_f64();
                    for (signal, value) in &d.signals {
                        writeln!(
                            w,
                            "{rel:.6},{line},{},{},{signal},{value:?}",
                            id_text(&f),
                            d.message
                        )
                        .map_err(|e| format!("{}: {e}", path.display()))?;
                        rows += 1;
                    }
                }
            }
            Err(msg) => {
                decode_errors += 1;
                stats.errors += 1;
                if stats.first_error.is_none() {
                    stats.first_error = Some((pos, msg));
                }
            }
        }
    }
    let frames_written = match (frames_out, &args.frames) {
        (Some((w, _)), _) => {
            w.finish().map_err(|e| e.to_string())?;
            Some(index)
        }
        (None, Some(path)) => {
            // No frames: still an (empty) log, so that a pipeline finds it.
            CanLogWriter::create(path, "can0", None)
                .and_then(CanLogWriter::finish)
                .map_err(|e| e.to_string())?;
            Some(0)
        }
        (None, None) => None,
    };
    if let Some((path, mut w)) = csv.take() {
        w.flush().map_err(|e| format!("{}: {e}", path.display()))?;
    }
    if !decoder.dbcs.is_empty() && by_id.values().all(|s| s.message.is_none()) {
        if let Some(f) = first_frame {
            // A wrong DBC: it describes none of the log's frames.
            let ids = by_id.keys().map(|(e, i, _)| (*e, *i)).collect();
            return Err(format!(
                "{}: {}",
                args.file.display(),
                sbw::can::log::bus_signals::unmatched(&decoder.dbcs, &f, &ids)
            )
            .into());
        }
    }

    let mut out = std::io::stdout().lock();
    let ifaces: Vec<String> = ifaces
        .into_iter()
        .map(|(k, n)| format!("{k} ({n})"))
        .collect();
    match span {
        Some((a, b)) => writeln!(
            out,
            "{}: {frames} frames, {error_frames} error frames, over {:.6} s ({} .. {}) on {}",
            args.file.display(),
            (b - a).as_secs_f64(),
            secs(a),
            secs(b),
            ifaces.join(", ")
        )?,
        None => writeln!(out, "{}: no frames", args.file.display())?,
    }
    let (skipped, first_skipped) = input.skipped();
    if skipped > 0 {
        write!(
            out,
            "{skipped} {} records that are not CAN frames skipped",
            input.format_name()
        )?;
        if let Some(at) = first_skipped {
            write!(out, " (first at {at})")?;
        }
        writeln!(out)?;
    }
    if !by_id.is_empty() {
        writeln!(
            out,
            "{:<10}  {:<34}  {:>8}  {:>6}",
            "id", "message", "frames", "errors"
        )?;
    }
    let mut unknown_ids = std::collections::BTreeSet::new();
    let mut unknown_frames = 0u64;
    for ((ext, id, remote), s) in &by_id {
        let mut idt = if *ext {
            format!("0x{id:08X}")
        } else {
            format!("0x{id:03X}")
        };
        if *remote {
            idt.push_str(" RTR");
        }
        let name = s.message.as_deref().unwrap_or("(unknown id)");
        if s.message.is_none() {
            unknown_ids.insert((*ext, *id));
            unknown_frames += s.frames;
        }
        write!(
            out,
            "{idt:<10}  {name:<34}  {:>8}  {:>6}",
            s.frames, s.errors
        )?;
        if let Some((pos, msg)) = &s.first_error {
            write!(out, "  first at {pos}: {msg}")?;
        }
        writeln!(out)?;
    }
    writeln!(
        out,
        "decoded {} frames, {decode_errors} decode errors, {} unknown ids ({} frames)",
        frames - unknown_frames - decode_errors,
        unknown_ids.len(),
        unknown_frames
    )?;
    if !decoder.e2e.is_empty() {
        let e2e: Vec<String> = decoder
            .e2e
            .iter()
            .map(|(k, n)| format!("{n} {k}"))
            .collect();
        writeln!(out, "torque sensor E2E: {}", e2e.join(", "))?;
    }
    if let Some(p) = &args.out {
        writeln!(out, "wrote {rows} signal rows to {}", p.display())?;
    }
    if let (Some(p), Some(n)) = (&args.frames, frames_written) {
        writeln!(out, "wrote {n} frames to {}", p.display())?;
    }
    if !beside.is_empty() {
        // Not decoded here (replay is about frames): say they are there.
        let list: Vec<String> = beside
            .iter()
            .map(|(t, n)| format!("{t} ({n} samples)"))
            .collect();
        writeln!(
            out,
            "signal groups beside the frames (read by sbw identify --log): {}",
            list.join(", ")
        )?;
    }
    Ok(())
}
