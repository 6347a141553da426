//! `sbw identify`: the feedback motor's `J_mot`, `b_mot` from a logged run
//! of one of the paper's three tests (§II.C–D, Fig. 2): H1 with Welch
//! spectra, the coherence gate (γ² ≥ 0.95 by default) and the weighted
//! gain/phase fit of `sbw_analysis::sysid`, with 95 % confidence intervals.
//!
//! What each test needs from the log (an `sbw simulate` MCAP or CSV log, or
//! a rig log with the same channels and metadata keys):
//!
//! | `--test` | channels | metadata |
//! |---|---|---|
//! | `passive` (a) | `/measurement.m_tb`, `/measurement.theta_mot` (`/command.m_mot` checked to be 0) | `controller = none` |
//! | `reference` (b) | `/command.m_mot`, `/measurement.m_tb` | `controller = reference`, `c_ref`, `k_ref`, `delay_samples`, `params_toml` (k_tb) |
//! | `motor` (c) | `/command.m_mot`, `/measurement.theta_mot` | `controller = motor`, `config = handsoff`, `delay_samples`, `params_toml` (wheel side) |
//!
//! A log without the `controller` key is checked on its data only; a log
//! whose metadata say another test ran is refused. `--params`/`--preset`
//! replace the log's parameters.
//!
//! An MDF4 log (`.mf4`: sbw's, asammdf's, ControlDesk's, CANape's) has its
//! θ_mot, M_tb, M_mot found by sbw's names in rad / Nm, or through
//! `--channel-map` ([`load_channel_map`]: the file's channel names, their
//! units and the scaling to SI); see `sbw::can::log::mdf4`.
//!
//! A **bus log** — an MDF4 file with CAN bus logging and no signal
//! channels, or a candump / ASC / BLF log — has its frames decoded with
//! DBC files (`--dbc`, default: sbw's DBC of `--motor` and the torque
//! sensor's) into θ_mot, M_tb, M_mot by the rule of
//! `sbw::can::log::bus_signals`: one sample per drive command frame
//! (SENSO-Wheel `Command`, ODrive `Set_Input_Torque`), with the latest
//! feedback position and torque-sensor value received up to it, in SI
//! units from the DBC's units. A channel map may name `MESSAGE.SIGNAL` as
//! a quantity's source. A DBC that describes none of the frames, a length
//! mismatch, a missing source are errors naming the file and the frame.
//! An MDF4 file with both signal groups and bus logging is read for its
//! signals, or, with `--dbc`, for its frames.
//!
//! `--retune` puts the identified `J_mot`, `b_mot` into the parameters,
//! tunes both controllers to the paper's targets ([`retune`]) and prints
//! the margins/bandwidth table of `sbw analyze` for them.
//!
//! `--json` prints one [`IdentifyJson`] object (serde_json), with the
//! `sbw analyze --json` document of the retuned parameters under `retune`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};
use sbw::analysis::margins::all_loop_margins;
use sbw::analysis::reproduce;
use sbw::analysis::sysid::plan::{Identified, MotorModel, Plan, Signal, TestKind};
use sbw::analysis::sysid::{SysIdError, WheelSide};
use sbw::can::log::read::{self, LogData};
use sbw::core::params::Params;
use serde::Serialize;

use super::{analyze, load_params, Error};

/// The test of a log.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum TestArg {
    /// (a) motor off, driver excitation: θ_mot/M_tb = 1/(J s² + b s) (5).
    Passive,
    /// (b) M_mot = c_ref θ_mot + k_ref ω_mot, driver excitation: M_tb/M_mot (6).
    Reference,
    /// (c) hands off, motor-torque excitation: θ_mot/M_mot = −1/(J s² + b s + Q).
    Motor,
}

impl From<TestArg> for TestKind {
    fn from(t: TestArg) -> Self {
        match t {
            TestArg::Passive => TestKind::Passive,
            TestArg::Reference => TestKind::Reference,
            TestArg::Motor => TestKind::Motor,
        }
    }
}

/// How test (c) is modelled.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum MotorModelArg {
    /// Wheel side known from the parameters: J_mot, b_mot at every frequency.
    Wheel,
    /// The paper's −1/(J s² + b s) far below the torsion mode (J_mot + J_s,
    /// b_mot + b_s; the known J_s, b_s are subtracted).
    Lumped,
}

/// `sbw identify …`
#[derive(Args, Debug)]
pub struct IdentifyArgs {
    /// Which of the paper's tests the log holds.
    #[arg(long, value_enum)]
    pub test: TestArg,
    /// The log: MCAP (from `sbw simulate --out x.mcap` or a rig run), CSV,
    /// MDF4 (`.mf4`: sbw's, asammdf's, ControlDesk's, CANape's; signals or
    /// CAN bus logging), or a bus log (`.log` candump, `.asc`, `.blf`)
    /// decoded with DBC files.
    #[arg(long, value_name = "FILE")]
    pub log: PathBuf,
    /// Print JSON: j_mot, b_mot, j_mot_ci, b_mot_ci, bins_used, …
    #[arg(long)]
    pub json: bool,
    /// Coherence gate: only bins with γ² at or above it are fitted.
    #[arg(long, default_value_t = 0.95)]
    pub coherence: f64,
    /// Welch segment length [samples] (default 8192).
    #[arg(long)]
    pub nperseg: Option<usize>,
    /// Lowest frequency fitted [Hz] (default: bin 20, 8 or 40 by test).
    #[arg(long)]
    pub f_min: Option<f64>,
    /// Highest frequency fitted [Hz] (default 60, 30 for reference).
    #[arg(long)]
    pub f_max: Option<f64>,
    /// Model of test (c).
    #[arg(long, value_enum, default_value_t = MotorModelArg::Wheel)]
    pub motor_model: MotorModelArg,
    /// Put the identified J_mot, b_mot into the parameters and print the
    /// loop margins and bandwidths.
    #[arg(long)]
    pub retune: bool,
    /// Parameter file (TOML) instead of the log's parameters.
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// Built-in preset instead of the log's parameters.
    #[arg(long)]
    pub preset: Option<String>,
    /// Channel map (TOML) of an MDF4 log: which of its channels are
    /// theta_mot, m_tb, m_mot, in which unit and with which scaling to SI
    /// (see `sbw::can::log::mdf4`; README "bring your rig's data"); of a
    /// bus log: `name = "MESSAGE.SIGNAL"` of the DBC files.
    #[arg(long, value_name = "FILE.toml")]
    pub channel_map: Option<PathBuf>,
    /// The drive protocol of a bus log (CAN bus-logging MDF4, candump,
    /// ASC, BLF): which of sbw's DBC files and default sources decode it.
    #[arg(
        long,
        value_parser = super::run::motor_parser([
            "SENSO-Wheel: Feedback.Position, TorqueSensor.M_tb, Command.Torque",
            "ODrive CANSimple: Get_Encoder_Estimates.Pos_Estimate, Set_Input_Torque.Input_Torque",
        ]),
        default_value = "sensowheel"
    )]
    pub motor: sbw::can::driver::DriveKind,
    /// The ODrive's node id of a bus log (--motor odrive; default 0).
    #[arg(long)]
    pub node_id: Option<u8>,
    /// Decode a bus log with this DBC file instead of sbw's (repeatable).
    #[arg(long, value_name = "FILE.dbc")]
    pub dbc: Vec<PathBuf>,
}

/// Read the log: a bus log (see the module docs) decoded into θ_mot, M_tb,
/// M_mot, otherwise [`read::read_with_map`].
fn read_log(
    a: &IdentifyArgs,
    map: Option<&sbw::can::log::mdf4::ChannelMap>,
) -> Result<LogData, Error> {
    use sbw::can::dbc::Dbc;
    use sbw::can::driver::DriveKind;
    use sbw::can::log::bus_signals::{self, Defaults};
    use sbw::can::log::canlog::{CanLogFormat, CanLogReader};
    let path = a.log.as_path();
    let is_mdf4 = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("mf4"));
    let frames: Vec<sbw::can::log::candump::Entry> = if is_mdf4 {
        let bytes =
            std::fs::read(path).map_err(|e| format!("{}: cannot read log: {e}", path.display()))?;
        let (mut log, frames) = sbw::can::log::mdf4::read_mdf4_with_frames(path, &bytes)?;
        if frames.is_empty() || (!log.topics.is_empty() && a.dbc.is_empty()) {
            // Signals (and any frames beside them are not needed).
            sbw::can::log::mdf4::resolve_sbw_signals(&mut log, map)?;
            return Ok(log);
        }
        frames.into_iter().map(|f| f.entry).collect()
    } else if CanLogFormat::from_path(path).is_some() {
        CanLogReader::open(path)
            .map_err(|e| e.to_string())?
            .map(|r| r.map(|(_, e)| e).map_err(|e| e.to_string()))
            .collect::<Result<_, _>>()?
    } else {
        if !a.dbc.is_empty() {
            return Err(format!(
                "{}: --dbc applies to bus logs (CAN bus-logging .mf4, .log, .asc, .blf)",
                path.display()
            )
            .into());
        }
        return Ok(read::read_with_map(path, map)?);
    };
    let defaults = match (a.motor, a.node_id) {
        (DriveKind::SensoWheel, Some(_)) => {
            return Err("--node-id applies to --motor odrive only".into())
        }
        (DriveKind::SensoWheel, None) => Defaults::sensowheel(),
        (DriveKind::ODrive, n) => {
            let n = n.unwrap_or(0);
            if n > 63 {
                return Err(format!("--node-id {n} outside 0..=63").into());
            }
            Defaults::odrive(n)
        }
    };
    let dbcs = if a.dbc.is_empty() {
        defaults.dbcs()
    } else {
        a.dbc
            .iter()
            .map(|p| Dbc::read(p))
            .collect::<Result<Vec<_>, _>>()?
    };
    let s = bus_signals::decode(path, &frames, &dbcs, &defaults, map)?;
    for (k, v) in &s.log.metadata {
        if let Some(q) = k.strip_prefix("source:") {
            eprintln!("bus log: {q} = {v}");
        }
    }
    eprintln!(
        "bus log: {} samples, one per drive command frame ({} before the first feedback and \
         torque-sensor values dropped)",
        s.log.topics.first().map_or(0, |t| t.t.len()),
        s.dropped
    );
    Ok(s.log)
}

/// Read a channel-map TOML: one table per sbw signal,
///
/// ```toml
/// [theta_mot]
/// name = "Model Root/Plant/theta_mot"   # the channel in the MDF4 file
/// unit = "deg"                          # the file must say this unit
/// factor = 0.017453292519943295         # SI = factor * value + offset
/// offset = 0.0
/// ```
pub fn load_channel_map(path: &Path) -> Result<sbw::can::log::mdf4::ChannelMap, Error> {
    use sbw::can::log::mdf4::{ChannelMap, MapEntry, SBW_SIGNALS};
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("{}: cannot read channel map: {e}", path.display()))?;
    let table: toml::Table = text
        .parse()
        .map_err(|e| format!("{}: not TOML: {e}", path.display()))?;
    let mut entries = Vec::new();
    for (signal, v) in &table {
        if !SBW_SIGNALS.iter().any(|(_, f, _)| f == signal) {
            return Err(format!(
                "{}: `[{signal}]` is not an sbw signal (theta_mot, m_tb, m_mot)",
                path.display()
            )
            .into());
        }
        let t = v
            .as_table()
            .ok_or_else(|| format!("{}: `{signal}` must be a table", path.display()))?;
        for k in t.keys() {
            if !matches!(k.as_str(), "name" | "unit" | "factor" | "offset") {
                return Err(format!(
                    "{}: [{signal}] `{k}`: known keys are name, unit, factor, offset",
                    path.display()
                )
                .into());
            }
        }
        let num = |k: &str, default: f64| -> Result<f64, Error> {
            match t.get(k) {
                None => Ok(default),
                Some(x) => x
                    .as_float()
                    .or_else(|| x.as_integer().map(|i| i as f64))
                    .filter(|f| f.is_finite())
                    .ok_or_else(|| {
                        format!("{}: [{signal}] {k} must be a finite number", path.display()).into()
                    }),
            }
        };
        let name = t
            .get("name")
            .and_then(|n| n.as_str())
            .ok_or_else(|| format!("{}: [{signal}] needs `name = \"…\"`", path.display()))?;
        let factor = num("factor", 1.0)?;
        if factor == 0.0 {
            return Err(format!("{}: [{signal}] factor 0", path.display()).into());
        }
        entries.push(MapEntry {
            signal: signal.clone(),
            name: name.to_string(),
            unit: t.get("unit").and_then(|u| u.as_str()).map(str::to_string),
            factor,
            offset: num("offset", 0.0)?,
        });
    }
    Ok(ChannelMap {
        path: path.to_path_buf(),
        entries,
    })
}

/// The metadata key naming the control law of a run.
const CONTROLLER_KEY: &str = "controller";

/// What the log's `controller` must say for each test, and how to make one.
fn expected_controller(t: TestKind) -> (&'static str, &'static str) {
    match t {
        TestKind::Passive => ("none", "sbw simulate --controller none"),
        TestKind::Reference => (
            "reference",
            "sbw simulate --controller reference --c-ref X --k-ref Y",
        ),
        TestKind::Motor => (
            "motor",
            "sbw simulate --controller motor --config hands-off",
        ),
    }
}

/// The log's parameters (`params_toml`), or `--params`/`--preset`.
fn parameters(a: &IdentifyArgs, log: &LogData) -> Result<Option<Params>, Error> {
    if a.params.is_some() || a.preset.is_some() {
        return Ok(Some(load_params(a.params.as_deref(), a.preset.as_deref())?));
    }
    match log.metadata.get("params_toml") {
        Some(text) => Params::from_toml(text).map(Some).map_err(|e| {
            format!(
                "{}: the log's parameters (params_toml) do not parse: {e}",
                log.path.display()
            )
            .into()
        }),
        None => Ok(None),
    }
}

fn meta_f64(log: &LogData, key: &str) -> Result<Option<f64>, Error> {
    match log.metadata.get(key) {
        None => Ok(None),
        Some(v) => v.trim().parse::<f64>().map(Some).map_err(|_| {
            format!(
                "{}: metadata `{key}` = `{v}` is not a number",
                log.path.display()
            )
            .into()
        }),
    }
}

/// The transport delay of the command (metadata `delay_samples`, 0 when
/// absent).
fn delay(log: &LogData) -> Result<u32, Error> {
    match meta_f64(log, "delay_samples")? {
        None => Ok(0),
        Some(d) if d == 0.0 || d == 1.0 => Ok(d as u32),
        Some(d) => Err(format!(
            "{}: metadata delay_samples = {d}: only 0 or 1 periods are modelled",
            log.path.display()
        )
        .into()),
    }
}

/// A signal's samples, checked finite.
fn samples(log: &LogData, s: Signal) -> Result<(&[f64], &[f64]), Error> {
    let (t, v) = log.signal(s.topic, s.field)?;
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(format!(
            "{}: channel {} has a non-finite value (NaN or infinite) at sample {i} \
             (t = {:.3} s); identification needs every sample",
            log.path.display(),
            s.channel(),
            t[i]
        )
        .into());
    }
    Ok((t, v))
}

/// The sampling rate of `t` \[Hz\], after checking it is uniform (no dropped
/// or repeated samples: the spectra assume equal spacing).
fn sample_rate(path: &Path, channel: &str, t: &[f64]) -> Result<f64, Error> {
    if t.len() < 2 {
        return Err(format!(
            "{}: channel {channel} has {} sample(s): too short to identify",
            path.display(),
            t.len()
        )
        .into());
    }
    let dt = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    if dt.is_nan() || dt <= 0.0 {
        return Err(format!("{}: channel {channel} has no time span", path.display()).into());
    }
    for (k, w) in t.windows(2).enumerate() {
        let d = w[1] - w[0];
        if (d - dt).abs() > 0.25 * dt {
            return Err(format!(
                "{}: channel {channel} is not uniformly sampled: step {d:.6} s at sample {k} \
                 (t = {:.3} s) against the mean {dt:.6} s (dropped or repeated samples)",
                path.display(),
                w[0]
            )
            .into());
        }
    }
    Ok(1.0 / dt)
}

/// Refuse a log recorded for another test: by its metadata when it has
/// them, by its data otherwise (and in addition).
fn check_test(kind: TestKind, log: &LogData) -> Result<Vec<String>, Error> {
    let mut notes = Vec::new();
    let path = log.path.display();
    let (want, how) = expected_controller(kind);
    match log.metadata.get(CONTROLLER_KEY) {
        Some(c) if c != want => {
            return Err(format!(
                "{path}: wrong test for this log: --test {kind} needs a run with controller \
                 `{want}` (`{how}`), but the log's controller is `{c}`"
            )
            .into());
        }
        Some(_) => {}
        None => notes.push(format!(
            "the log has no `{CONTROLLER_KEY}` metadata: assuming a {kind} test ({how})"
        )),
    }
    if kind == TestKind::Motor {
        if let Some(c) = log.metadata.get("config") {
            if c != "handsoff" {
                return Err(format!(
                    "{path}: wrong test for this log: --test motor is the hands-off test, \
                     but the log's plant configuration is `{c}`"
                )
                .into());
            }
        }
    }
    let cmd = log.signal(Signal::M_MOT.topic, Signal::M_MOT.field).ok();
    let peak = cmd.map(|(_, v)| v.iter().fold(0.0f64, |m, x| m.max(x.abs())));
    match (kind, peak) {
        (TestKind::Passive, Some(p)) if p > 0.0 => {
            return Err(format!(
                "{path}: wrong test for this log: --test passive needs M_mot = 0, but the \
                 motor was active (|/command.m_mot| up to {p:.3} Nm)"
            )
            .into());
        }
        (TestKind::Reference | TestKind::Motor, Some(0.0)) => {
            return Err(format!(
                "{path}: the input /command.m_mot is zero throughout: the motor did not act, \
                 nothing to identify for --test {kind}"
            )
            .into());
        }
        _ => {}
    }
    Ok(notes)
}

/// Check the command against what reached the motor
/// (`/command.m_mot_applied`, when logged): it must arrive `delay` periods
/// later (the hold model of (6) and of test (c) depends on it), and the
/// drive must not have clipped it (the models are linear).
fn check_command(log: &LogData, delay: u32) -> Result<(), Error> {
    let (Ok((_, cmd)), Ok((_, applied))) = (
        log.signal("/command", "m_mot"),
        log.signal("/command", "m_mot_applied"),
    ) else {
        return Ok(());
    };
    let mismatches = |d: usize| {
        applied
            .iter()
            .skip(d)
            .zip(cmd)
            .filter(|(a, c)| (**a - **c).abs() > 1e-9 * (1.0 + c.abs()))
            .count()
    };
    let d = delay as usize;
    let (here, other) = (mismatches(d), mismatches(1 - d));
    if here == 0 {
        return Ok(());
    }
    if 10 * other < here {
        return Err(format!(
            "{}: the command reaches the motor {} period(s) after it is issued              (/command.m_mot_applied), but the log's delay_samples is {delay}: the              transport delay in the metadata is wrong or missing",
            log.path.display(),
            1 - d
        )
        .into());
    }
    let peak = applied.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    Err(format!(
        "{}: the drive limited the motor torque in {here} periods (at {peak:.2} Nm): \
         the linear model does not hold; lower the excitation amplitude",
        log.path.display()
    )
    .into())
}

/// Build the plan of the test from the log and the arguments.
fn plan(a: &IdentifyArgs, log: &LogData, params: Option<&Params>, fs: f64) -> Result<Plan, Error> {
    let path = log.path.display();
    let kind = TestKind::from(a.test);
    let need_params = |what: &str| -> Result<&Params, Error> {
        params.ok_or_else(|| {
            format!(
                "{path}: the log carries no parameters (params_toml) and --test {kind} needs \
                 {what}: give --params FILE or --preset NAME"
            )
            .into()
        })
    };
    let mut plan = match kind {
        TestKind::Passive => Plan::passive(fs),
        TestKind::Reference => {
            let get = |key: &str| -> Result<f64, Error> {
                meta_f64(log, key)?.ok_or_else(|| {
                    format!(
                        "{path}: --test reference needs the known law's {key} from the log's \
                         metadata (`{key}`), which this log does not have"
                    )
                    .into()
                })
            };
            let (c_ref, k_ref) = (get("c_ref")?, get("k_ref")?);
            let k_tb = need_params("the torsion-bar damping k_tb")?.plant.k_tb;
            Plan::reference(fs, c_ref, k_ref, k_tb, delay(log)?)
        }
        TestKind::Motor => {
            let p = need_params("the wheel side (J_s, b_s, c_tb, k_tb)")?;
            let how = match a.motor_model {
                MotorModelArg::Wheel => MotorModel::Wheel,
                MotorModelArg::Lumped => MotorModel::Lumped,
            };
            Plan::motor(fs, WheelSide::from_plant(&p.plant), delay(log)?, how)
        }
    };
    if let Some(n) = a.nperseg {
        if n < 16 {
            return Err(format!("--nperseg must be at least 16, got {n}").into());
        }
        plan = plan.with_nperseg(n);
    }
    if !(0.0..=1.0).contains(&a.coherence) {
        return Err(format!("--coherence must be in [0, 1], got {}", a.coherence).into());
    }
    plan = plan.with_coherence(a.coherence);
    let (lo, hi) = (
        a.f_min.unwrap_or(plan.options.f_min),
        a.f_max.unwrap_or(plan.options.f_max),
    );
    if !(lo >= 0.0 && hi > lo && hi.is_finite()) {
        return Err(format!("need 0 <= --f-min < --f-max, got {lo} and {hi} Hz").into());
    }
    Ok(plan.with_band(lo, hi))
}

/// Turn a sysid error into a message that says what to do.
fn explain(e: SysIdError, plan: &Plan, n: usize, log: &Path) -> Error {
    let log = log.display();
    match e {
        SysIdError::TooShort { len, nperseg } => format!(
            "{log}: log too short: {len} samples ({:.1} s) but one Welch segment needs \
             nperseg = {nperseg}; record a longer run or give a smaller --nperseg",
            len as f64 / plan.welch.fs
        )
        .into(),
        SysIdError::TooFewBins {
            passed,
            required,
            threshold,
        } => format!(
            "{log}: excitation too weak to identify: only {passed} frequency bins in \
             {:.2}–{:.2} Hz have coherence >= {threshold} (need {required}); excite harder or \
             over a wider band, record longer, or lower --coherence",
            plan.options.f_min, plan.options.f_max
        )
        .into(),
        other => format!("{log}: identification failed ({n} samples): {other}").into(),
    }
}

/// The gain design for the identified plant: the torque and the position
/// gains tuned (`sbw tune`) to the paper's targets (35° / 12 Hz, 42° /
/// 5 Hz, worst case over J_arm). A target the identified plant cannot
/// reach keeps that controller's present gains, and says so.
fn retune(p: Params) -> Result<Params, Error> {
    use sbw::analysis::tune::{tune_params, Request};
    let mut out = p;
    for (name, req) in [
        ("torque", Request::torque(35.0, 12.0)),
        ("position", Request::position(42.0, 5.0)),
    ] {
        match tune_params(&out, &req) {
            Ok((q, _)) => {
                out.gains = q.gains;
                eprintln!("retuned {name} gains to the paper's target for the identified plant");
            }
            Err(e) => eprintln!("{name} gains kept: {e}"),
        }
    }
    Ok(out)
}

/// Run `sbw identify`.
pub fn run(a: &IdentifyArgs) -> Result<(), Error> {
    let map = a.channel_map.as_deref().map(load_channel_map).transpose()?;
    let log = read_log(a, map.as_ref())?;
    let kind = TestKind::from(a.test);
    let notes = check_test(kind, &log)?;
    let params = parameters(a, &log)?;
    // The channels: input and output of the test, sampled together.
    let probe = plan(a, &log, params.as_ref(), 1000.0)?;
    let (tu, u) = samples(&log, probe.input)?;
    let (ty, y) = samples(&log, probe.output)?;
    if tu.len() != ty.len() || tu.iter().zip(ty).any(|(p, q)| (p - q).abs() > 1e-7) {
        return Err(format!(
            "{}: {} and {} are not sampled at the same instants ({} and {} samples)",
            log.path.display(),
            probe.input.channel(),
            probe.output.channel(),
            tu.len(),
            ty.len()
        )
        .into());
    }
    let fs = sample_rate(&log.path, &probe.input.channel(), tu)?;
    let plan = plan(a, &log, params.as_ref(), fs)?;
    if matches!(kind, TestKind::Reference | TestKind::Motor) {
        check_command(&log, delay(&log)?)?;
    }
    let id = plan
        .identify(u, y)
        .map_err(|e| explain(e, &plan, u.len(), &log.path))?;

    let retuned = if a.retune {
        let mut p = params.ok_or_else(|| {
            format!(
                "{}: --retune needs the plant and gains: the log carries no parameters \
                 (params_toml); give --params FILE or --preset NAME",
                log.path.display()
            )
        })?;
        p.plant.j_mot = id.j_mot.value;
        p.plant.b_mot = id.b_mot.value;
        p.validate().map_err(|e| {
            format!("the identified J_mot, b_mot do not make valid parameters: {e}")
        })?;
        Some(retune(p)?)
    } else {
        None
    };

    if a.json {
        let analysed = match &retuned {
            Some(p) => Some((
                p,
                all_loop_margins(p)?,
                analyze::bandwidths(p)?,
                reproduce::targets(p)?,
            )),
            None => None,
        };
        let mut out = IdentifyJson::new(&plan, &id, u.len(), params.as_ref());
        if let Some((p, loops, bws, targets)) = &analysed {
            out.retune = Some(analyze::report(p, loops, bws, targets));
        }
        println!("{}", serde_json::to_string(&out)?);
    } else {
        for n in &notes {
            eprintln!("note: {n}");
        }
        print!("{}", text(&plan, &id, &log, u.len(), params.as_ref()));
        if let Some(p) = &retuned {
            println!();
            println!(
                "retune: identified J_mot = {:.5e}, b_mot = {:.5e} in the parameters; gains \
                 K_p,M {:.4}, K_i,M {:.2}, K_p,θ {:.3}, K_d,θ {:.4}, K_i,θ {:.2}, K_d2,θ {:.5}",
                p.plant.j_mot,
                p.plant.b_mot,
                p.gains.torque.kp,
                p.gains.torque.ki,
                p.gains.position.kp,
                p.gains.position.kd,
                p.gains.position.ki,
                p.gains.position.kd2
            );
            let loops = all_loop_margins(p)?;
            let bws = analyze::bandwidths(p)?;
            let targets = reproduce::targets(p)?;
            print!("{}", analyze::text(&loops, &bws, &targets));
        }
    }
    Ok(())
}

fn model_name(plan: &Plan) -> &'static str {
    use sbw::analysis::sysid::Test;
    match plan.model.test {
        Test::Passive => "(5) theta_mot/M_tb = 1/(J s^2 + b s)",
        Test::Reference(_) => {
            "(6) M_tb/M_mot = 1 + (J s^2 + b s)/(k_ref s + c_ref), sampled-law terms"
        }
        Test::MotorLumped => "theta_mot/M_mot = -1/(J s^2 + b s) (lumped: J_mot + J_s)",
        Test::MotorWithWheel(_) => "theta_mot/M_mot = -1/(J s^2 + b s + Q(s)), wheel side known",
    }
}

fn rel(e: &sbw::analysis::sysid::Estimate) -> f64 {
    100.0 * (e.ci95[1] - e.ci95[0]) / 2.0 / e.value.abs()
}

fn text(plan: &Plan, id: &Identified, log: &LogData, n: usize, p: Option<&Params>) -> String {
    let mut s = String::new();
    let f = &id.fit;
    let in_band = id
        .frf
        .freqs
        .iter()
        .filter(|&&x| x > 0.0 && x >= plan.options.f_min && x <= plan.options.f_max)
        .count();
    let _ = writeln!(
        s,
        "identify: test {} on {} ({n} samples, {:.1} s at {:.0} Hz)",
        plan.kind,
        log.path.display(),
        n as f64 / plan.welch.fs,
        plan.welch.fs
    );
    let _ = writeln!(
        s,
        "  {} -> {}, model {}",
        plan.input.channel(),
        plan.output.channel(),
        model_name(plan)
    );
    let _ = writeln!(
        s,
        "  Welch: Hann, nperseg {} ({:.3} Hz bins), 50 % overlap, {} segments",
        plan.welch.nperseg,
        plan.welch.fs / plan.welch.nperseg as f64,
        id.frf.segments
    );
    let _ = writeln!(
        s,
        "  coherence gate {} in {:.2}-{:.2} Hz: {} of {in_band} bins kept",
        plan.options.coherence_min, plan.options.f_min, plan.options.f_max, f.bins_used
    );
    for (name, unit, e) in [
        ("J_mot", "kg m^2", &id.j_mot),
        ("b_mot", "Nms/rad", &id.b_mot),
    ] {
        let _ = writeln!(
            s,
            "  {name} = {:.5e} {unit:<8} 95 % CI [{:.5e}, {:.5e}] (+-{:.2} %)",
            e.value,
            e.ci95[0],
            e.ci95[1],
            rel(e)
        );
    }
    let _ = writeln!(
        s,
        "  fit residuals: RMS gain {:.3} dB, RMS phase {:.3} deg; sigma^2 {:.3e}, {} Gauss-Newton iterations, t95 {:.3} (nu {:.0})",
        f.rms_log_gain * 20.0 / core::f64::consts::LN_10,
        f.rms_phase.to_degrees(),
        f.sigma2,
        f.iterations,
        f.t95,
        f.dof
    );
    if let Some(p) = p {
        let _ = writeln!(
            s,
            "  parameters of the log: J_mot = {:.5e} ({:+.2} %), b_mot = {:.5e} ({:+.2} %)",
            p.plant.j_mot,
            100.0 * (id.j_mot.value / p.plant.j_mot - 1.0),
            p.plant.b_mot,
            100.0 * (id.b_mot.value / p.plant.b_mot - 1.0)
        );
    }
    s
}

/// The `--json` document. serde_json writes a non-finite number as
/// `null`.
#[derive(Serialize)]
pub struct IdentifyJson<'a> {
    j_mot: f64,
    b_mot: f64,
    j_mot_ci: [f64; 2],
    b_mot_ci: [f64; 2],
    bins_used: usize,
    j_mot_std_err: f64,
    b_mot_std_err: f64,
    test: String,
    samples: usize,
    fs: f64,
    nperseg: usize,
    coherence_min: f64,
    f_min: f64,
    f_max: f64,
    rms_gain_db: f64,
    rms_phase_deg: f64,
    sigma2: f64,
    dof: f64,
    /// The parameters' `J_mot`, `b_mot` (when the log or the arguments
    /// give parameters).
    #[serde(skip_serializing_if = "Option::is_none")]
    params_j_mot: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    params_b_mot: Option<f64>,
    /// `sbw analyze --json` of the retuned parameters (`--retune`).
    #[serde(skip_serializing_if = "Option::is_none")]
    retune: Option<analyze::Report<'a>>,
}

impl IdentifyJson<'_> {
    fn new(plan: &Plan, id: &Identified, n: usize, p: Option<&Params>) -> Self {
        let f = &id.fit;
        IdentifyJson {
            j_mot: id.j_mot.value,
            b_mot: id.b_mot.value,
            j_mot_ci: id.j_mot.ci95,
            b_mot_ci: id.b_mot.ci95,
            bins_used: f.bins_used,
            j_mot_std_err: id.j_mot.std_err,
            b_mot_std_err: id.b_mot.std_err,
            test: plan.kind.to_string(),
            samples: n,
            fs: plan.welch.fs,
            nperseg: plan.welch.nperseg,
            coherence_min: plan.options.coherence_min,
            f_min: plan.options.f_min,
            f_max: plan.options.f_max,
            rms_gain_db: f.rms_log_gain * 20.0 / core::f64::consts::LN_10,
            rms_phase_deg: f.rms_phase.to_degrees(),
            sigma2: f.sigma2,
            dof: f.dof,
            params_j_mot: p.map(|p| p.plant.j_mot),
            params_b_mot: p.map(|p| p.plant.b_mot),
            retune: None,
        }
    }
}
