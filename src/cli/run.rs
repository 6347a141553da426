//! `sbw run`: a haptic controller driving a feedback motor over CAN at
//! 1 kHz — on the in-process virtual bus against the simulated rig (a
//! virtual SENSO-Wheel or ODrive with the plant, the driver and an
//! E2E-protected torque sensor), or on a SocketCAN interface against a real
//! drive or `sbw virtual-wheel` in a second process.
//!
//! One period is [`Session::tick`]: the drive's feedback and the torque
//! sensor's frame in, the supervisor's checks, the controller, the
//! command out. With `--realtime` (always on SocketCAN) the periods run at
//! absolute 1 ms deadlines on the monotonic clock, with best-effort
//! SCHED_FIFO and locked memory, and the run ends with the jitter figures;
//! without it the virtual bus runs in simulated time, as fast as it can.
//! Besides the simulator's signal topics each period logs its timing
//! (`/latency`) and the supervisor's state (`/supervisor`), see
//! [`period_topics`](super::period_topics).
//! Logs (`--out`) go through a preallocated ring to a logging thread, so
//! the loop never waits on the disk; that thread flushes them every
//! `--flush-interval-ms` (default 1000) of wall-clock time, so a run
//! killed with `kill -9` keeps all but the last interval (`sbw log recover`
//! makes the cut-off file complete again).

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Duration;

use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
use clap::Args;
use sbw::analysis::sim::scenario::ControllerChoice;
use sbw::analysis::sim::{self, Options, PlantState, Sample, CHANNELS, N_SIGNALS};
use sbw::can::bus::{CanBus, Census, Filter, SocketCanBus, Tap, VirtualBus};
use sbw::can::clock::{Clock, RtClock, SimClock};
use sbw::can::codec::odrive::NodeId;
use sbw::can::codec::torque_sensor::TorqueSensorConfig;
use sbw::can::driver::{
    DriveKind, MotorDriver, ODrive, ODriveConfig, SensoWheel, SensoWheelConfig,
};
use sbw::can::hil::{
    HilBus, PlantSim, PlantStart, Rig, RigSample, VirtualDrive, VirtualODrive, VirtualODriveConfig,
    VirtualSensoWheel, VirtualSensoWheelConfig, VirtualTorqueSensor,
};
use sbw::can::log::thread::{Logger, LoggerConfig};
use sbw::can::log::Channel;
use sbw::can::runtime::Tick;
use sbw::can::session::{Session, TickReport};
use sbw::can::supervisor::{SafeState, SupervisorConfig};
use sbw::core::control::{Controller, Haptic, Kind, Limits, SafetyConfig};
use sbw::core::excitation::Excitation;
use sbw::core::params::Params;
use sbw::core::plant::Config;

use super::pacing::paced;
use super::period_topics;
use super::preflight::{self as safety, PreflightArgs, RunController};
use super::simulate::controller_parser;
use super::{load_params_or, Error};

/// The loop period of `sbw run` and `sbw virtual-wheel` (1 kHz).
const PERIOD: Duration = Duration::from_millis(1);

/// `--motor`: a [`DriveKind`] by its [`name`](DriveKind::name), each
/// possible value with its line of `help` (in [`DriveKind::ALL`] order).
pub fn motor_parser(help: [&'static str; 2]) -> impl TypedValueParser<Value = DriveKind> {
    let values = DriveKind::ALL
        .into_iter()
        .zip(help)
        .map(|(k, h)| PossibleValue::new(k.name()).help(h));
    PossibleValuesParser::new(values).try_map(|s| s.parse::<DriveKind>())
}

/// The help of `--motor`'s values in `sbw run` and `sbw virtual-wheel`.
const MOTOR_HELP: [&str; 2] = [
    "SENSO-Wheel normal mode (0x200/0x201/0x210/0x211)",
    "ODrive CANSimple",
];

/// A `--controller` parser offering the three haptic controllers of
/// [`ControllerChoice`], as their [`Kind`].
fn haptic_parser() -> impl TypedValueParser<Value = Kind> {
    controller_parser(&ControllerChoice::HAPTIC).try_map(|c| {
        c.kind()
            .ok_or_else(|| format!("`{}` is not a haptic controller", c.name()))
    })
}

/// `sbw run --bus virtual|socketcan:IFACE --motor sensowheel|odrive …`
#[derive(Args)]
pub struct RunArgs {
    /// `virtual` (in-process bus with the simulated rig) or
    /// `socketcan:IFACE` (e.g. `socketcan:can0`, `socketcan:vcan0`).
    #[arg(long, default_value = "virtual")]
    bus: String,
    /// The drive's protocol.
    #[arg(long, value_parser = motor_parser(MOTOR_HELP), default_value_t = DriveKind::SensoWheel)]
    motor: DriveKind,
    /// ODrive node id (0..=63).
    #[arg(long, default_value_t = 1)]
    node_id: u8,
    /// The haptic controller.
    #[arg(long, value_parser = haptic_parser(), default_value = "torque")]
    controller: Kind,
    /// Pace the loop at 1 ms absolute deadlines on the monotonic clock
    /// (always on for SocketCAN).
    #[arg(long)]
    realtime: bool,
    /// Run time [s].
    #[arg(long, default_value_t = 10.0, allow_negative_numbers = true)]
    duration: f64,
    /// Log file (`.mcap`, or `.mf4` for ASAM MDF 4; both flushed every
    /// `--flush-interval-ms`, so a killed run keeps all but its last
    /// interval): the signals, the period's timing (`/latency`), the
    /// supervisor's state (`/supervisor`) and the raw frames (`/can/rx`,
    /// `/can/tx`; in MDF4 as ASAM CAN bus logging).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Also write the raw frames as a bus log, in the format of the
    /// extension: `.log` (`candump -L`), `.asc` or `.blf` (Vector
    /// CANalyzer / CANoe); all three are read by `sbw replay`.
    #[arg(long, alias = "candump", value_name = "FILE.{log,asc,blf}")]
    canlog: Option<PathBuf>,
    /// Serve the loop's channels live over the Foxglove WebSocket protocol
    /// on ADDR (default 127.0.0.1:8765; open it in the Foxglove app or
    /// Lichtblick): every log topic, `/supervisor` and `/latency`
    /// included, and the raw frames to clients that subscribe to them.
    /// No hardware: `sbw simulate --realtime --live`.
    /// The loop never waits for it: records reach it through the logger's
    /// ring (drops counted and reported).
    #[cfg(feature = "live")]
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = super::live::DEFAULT_ADDR)]
    live: Option<String>,
    /// Flush the logs (close the MCAP chunk) every N ms of wall-clock
    /// time: a run killed with `kill -9` loses at most the last interval
    /// (`sbw log recover` repairs the file).
    #[arg(
        long,
        value_name = "N",
        default_value_t = 1000.0,
        allow_negative_numbers = true
    )]
    flush_interval_ms: f64,
    /// Also `fsync` the log at every flush (survives a power cut; each
    /// flush then waits for the disk, on the logging thread).
    #[arg(long)]
    fsync: bool,
    #[command(flatten)]
    source: ParamSource,
    #[command(flatten)]
    timing: Timing,
    /// Seed of the virtual rig's driver and sensor noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    #[command(flatten)]
    preflight: PreflightArgs,
}

/// The time limits of bring-up and of the supervisor. The defaults are
/// those of a real drive on a real bus; a slow bus (an emulated guest, a
/// loaded machine) needs wider ones, and the run reports its timing
/// (missed deadlines, the lateness histogram) so that the widening is
/// visible, never hidden.
#[derive(Args, Clone, Copy, Debug)]
pub struct Timing {
    /// How long bring-up looks for the drive [ms]: a drive still booting
    /// when the host starts is normal on a bench. SENSO-Wheel: the first
    /// request is repeated every answer timeout; ODrive: the first
    /// heartbeat is awaited.
    #[arg(long, value_name = "MS", default_value_t = 3000)]
    bring_up_timeout_ms: u64,
    /// How long each later set-up step waits for the drive's answer [ms]
    /// (default: SENSO-Wheel 100, ODrive 300).
    #[arg(long, value_name = "MS")]
    answer_timeout_ms: Option<u64>,
    /// How old the drive's last status (SENSO-Wheel 0x210, ODrive
    /// heartbeat) may be before the link counts as lost [ms] (default:
    /// SENSO-Wheel 35, ODrive 350).
    #[arg(long, value_name = "MS")]
    status_timeout_ms: Option<u64>,
    /// Periods without fresh drive feedback before the supervisor trips.
    #[arg(long, value_name = "N", default_value_t = SupervisorConfig::default().feedback_timeout_cycles)]
    feedback_timeout_periods: u32,
    /// Periods without a fresh torque-sensor sample before the supervisor
    /// trips.
    #[arg(long, value_name = "N", default_value_t = SupervisorConfig::default().sensor_timeout_cycles)]
    sensor_timeout_periods: u32,
    /// The fastest plausible motor rate [rad/s]: a larger angle step
    /// between two periods is a glitch. A host that stalls reads a backlog
    /// of feedback frames in a few periods, which looks faster than it was
    /// (frames are timed when read); such a host needs a higher bound.
    #[arg(
        long,
        value_name = "RAD_S",
        default_value_t = SupervisorConfig::default().max_rate,
        allow_negative_numbers = true
    )]
    max_rate: f64,
}

impl Default for Timing {
    fn default() -> Self {
        let sup = SupervisorConfig::default();
        Timing {
            bring_up_timeout_ms: 3000,
            answer_timeout_ms: None,
            status_timeout_ms: None,
            feedback_timeout_periods: sup.feedback_timeout_cycles,
            sensor_timeout_periods: sup.sensor_timeout_cycles,
            max_rate: sup.max_rate,
        }
    }
}

/// The longest time limit `sbw run` takes [ms] (one minute).
const MAX_TIMING_MS: u64 = 60_000;

impl Timing {
    /// Check the limits (each in 1..=60000 ms, periods in 1..=10000, the
    /// rate in (0, 10000] rad/s).
    fn check(&self) -> Result<(), Error> {
        let ms = [
            ("--bring-up-timeout-ms", Some(self.bring_up_timeout_ms)),
            ("--answer-timeout-ms", self.answer_timeout_ms),
            ("--status-timeout-ms", self.status_timeout_ms),
        ];
        for (name, v) in ms {
            if let Some(v) = v {
                if !(1..=MAX_TIMING_MS).contains(&v) {
                    return Err(format!("{name} must be in 1..={MAX_TIMING_MS} ms, got {v}").into());
                }
            }
        }
        for (name, v) in [
            ("--feedback-timeout-periods", self.feedback_timeout_periods),
            ("--sensor-timeout-periods", self.sensor_timeout_periods),
        ] {
            if !(1..=10_000).contains(&v) {
                return Err(format!("{name} must be in 1..=10000, got {v}").into());
            }
        }
        if !(self.max_rate.is_finite() && self.max_rate > 0.0 && self.max_rate <= 10_000.0) {
            return Err(format!(
                "--max-rate must be in (0, 10000] rad/s, got {}",
                self.max_rate
            )
            .into());
        }
        Ok(())
    }

    /// The supervisor's settings with these limits.
    fn supervisor(&self) -> SupervisorConfig {
        SupervisorConfig {
            feedback_timeout_cycles: self.feedback_timeout_periods,
            sensor_timeout_cycles: self.sensor_timeout_periods,
            max_rate: self.max_rate,
            ..SupervisorConfig::default()
        }
    }
}

/// Where the parameters of `sbw run` and `sbw virtual-wheel` come from.
#[derive(Args)]
struct ParamSource {
    /// Parameter file (TOML).
    #[arg(long)]
    params: Option<PathBuf>,
    /// Built-in preset (default `rig`, robust at one sample of bus delay; `chugh2018` is the paper's continuous calibration).
    #[arg(long)]
    preset: Option<String>,
}

impl ParamSource {
    fn load(&self) -> Result<Params, Error> {
        load_params_or(
            self.params.as_deref(),
            self.preset.as_deref(),
            sbw::core::params::RIG_PRESET,
        )
    }
}

/// The bus a run uses.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum BusSpec {
    /// The in-process virtual bus with the simulated rig.
    Virtual,
    /// A SocketCAN interface.
    SocketCan(String),
}

/// Parse `virtual` or `socketcan:IFACE`.
pub fn parse_bus(s: &str) -> Result<BusSpec, Error> {
    if s == "virtual" {
        return Ok(BusSpec::Virtual);
    }
    match s.strip_prefix("socketcan:") {
        Some(iface) if !iface.is_empty() && iface.len() < 16 => {
            Ok(BusSpec::SocketCan(iface.to_string()))
        }
        Some(_) => Err(format!(
            "--bus `{s}`: the interface name must be 1–15 characters (e.g. socketcan:can0)"
        )
        .into()),
        None => Err(format!("--bus `{s}`: expected `virtual` or `socketcan:IFACE`").into()),
    }
}

/// The virtual rig's driver manoeuvre: the demo's (hands on with the arm
/// impedance, a 40-tone multisine 0.2–10 Hz, 0.05 rad RMS).
pub const RIG_EXCITATION: Excitation = Excitation::Multisine {
    rms: 0.05,
    f0: 0.2,
    f1: 10.0,
    tones: 40,
};

fn node(id: u8) -> Result<NodeId, Error> {
    NodeId::new(id).ok_or_else(|| format!("--node-id {id}: must be 0..=63").into())
}

/// The host's driver for `motor`, with the time limits of `t`.
pub fn host_driver(
    motor: DriveKind,
    node_id: u8,
    t: &Timing,
) -> Result<Box<dyn MotorDriver>, Error> {
    let ms = Duration::from_millis;
    Ok(match motor {
        DriveKind::SensoWheel => {
            let mut c = SensoWheelConfig {
                bring_up_timeout: ms(t.bring_up_timeout_ms),
                ..SensoWheelConfig::default()
            };
            if let Some(a) = t.answer_timeout_ms {
                c.answer_timeout = ms(a);
            }
            if let Some(st) = t.status_timeout_ms {
                c.status_timeout = ms(st);
            }
            Box::new(SensoWheel::new(c))
        }
        DriveKind::ODrive => {
            let mut c = ODriveConfig::new(node(node_id)?);
            c.bring_up_timeout = ms(t.bring_up_timeout_ms);
            if let Some(a) = t.answer_timeout_ms {
                c.answer_timeout = ms(a);
            }
            if let Some(st) = t.status_timeout_ms {
                c.heartbeat_timeout = ms(st);
            }
            Box::new(ODrive::new(c))
        }
    })
}

/// The simulated drive for `motor`; `watchdog` replaces its CAN
/// watchdog's default timeout.
pub fn virtual_drive(
    motor: DriveKind,
    node_id: u8,
    watchdog: Option<Duration>,
) -> Result<VirtualDrive, Error> {
    Ok(match motor {
        DriveKind::SensoWheel => {
            let mut c = VirtualSensoWheelConfig::default();
            if let Some(w) = watchdog {
                c.watchdog_timeout = w;
            }
            VirtualDrive::SensoWheel(VirtualSensoWheel::new(c))
        }
        DriveKind::ODrive => {
            let mut c = VirtualODriveConfig::new(node(node_id)?);
            if watchdog.is_some() {
                c.watchdog_timeout = watchdog;
            }
            VirtualDrive::ODrive(VirtualODrive::new(c))
        }
    })
}

/// A session on the virtual bus against the simulated rig, brought up and
/// enabled (in simulated time).
pub type HilSession = Session<Tap<HilBus, TAP_FRAMES>, Box<dyn MotorDriver>, RunController>;

/// Distinct identifiers a SocketCAN run counts by id (bring-up
/// diagnosis, the run's summary); further ones are counted together.
const CENSUS_IDS: usize = 32;

/// Frames one period may send and receive that the log keeps (a period
/// has a handful; more are counted as lost).
pub const TAP_FRAMES: usize = 64;

/// Build, bring up and enable a session of `kind` over the virtual bus
/// (default runtime safety, [`SafetyConfig::DEFAULT`]).
pub fn hil_session(
    p: &Params,
    kind: Kind,
    motor: DriveKind,
    node_id: u8,
    excitation: Excitation,
    seed: u64,
    timing: &Timing,
) -> Result<(HilSession, SimClock), Error> {
    hil_session_with(
        p,
        kind,
        motor,
        node_id,
        excitation,
        seed,
        timing,
        &SafetyConfig::DEFAULT,
    )
}

/// [`hil_session`] with the runtime-safety settings `safety`.
#[allow(clippy::too_many_arguments)]
pub fn hil_session_with(
    p: &Params,
    kind: Kind,
    motor: DriveKind,
    node_id: u8,
    excitation: Excitation,
    seed: u64,
    timing: &Timing,
    safety: &SafetyConfig,
) -> Result<(HilSession, SimClock), Error> {
    let clock = SimClock::new();
    let bus = VirtualBus::new(clock.clone(), seed);
    let plant = PlantSim::new(p, Config::Impedance, excitation, seed, &Options::default())?;
    let sensor = TorqueSensorConfig::DEFAULT;
    let hil = HilBus::new(
        &bus,
        plant,
        virtual_drive(motor, node_id, None)?,
        Some(sensor),
        PlantStart::OnEnable,
    )?;
    let h = safety::controller(p, &Limits::default(), kind, safety)?;
    let mut s = Session::new(
        Tap::new(hil),
        host_driver(motor, node_id, timing)?,
        h,
        timing.supervisor(),
        Some(sensor),
    )?;
    s.start(&clock)?;
    // The log starts with the first period; bring-up traffic is not kept.
    let _ = s.bus_mut().drain(|_, _| {});
    Ok((s, clock))
}

/// One period as a [`Sample`] (the simulator's log layout): what the host
/// measured and commanded, the controller's internals and, where the rig
/// is simulated, the true plant.
pub fn sample(
    t: f64,
    r: &TickReport,
    c: &Haptic<f64>,
    rig: Option<&RigSample>,
    m_arm: f64,
    excitation: (f64, f64),
) -> Sample {
    let (theta_mot, m_tb) = r.measurement.unwrap_or((f64::NAN, f64::NAN));
    let sig = c.signals();
    let plant = match rig {
        Some(rig) => rig.plant,
        None => {
            let fb = r.feedback;
            PlantState {
                theta_s: f64::NAN,
                omega_s: f64::NAN,
                theta_mot: fb.map_or(f64::NAN, |f| f.theta_mot),
                omega_mot: fb.map_or(f64::NAN, |f| f.omega_mot),
                m_tb,
            }
        }
    };
    Sample {
        t,
        theta_mot,
        m_tb,
        m_mot: r.controller,
        m_mot_applied: rig.map_or(r.sent.unwrap_or(0.0), |g| g.m_mot_applied),
        reference: sig.reference,
        error: sig.error,
        integrator: sig.integrator,
        saturated: f64::from(u8::from(sig.saturated)),
        fault: f64::from(u8::from(r.fault.is_some() || r.state != SafeState::Running)),
        excitation: excitation.0,
        excitation_rate: excitation.1,
        m_arm,
        plant,
    }
}

/// One period of a virtual-bus session at the rig's next tick (simulated
/// time): the tick's time since `t0`, its report and its [`Sample`].
fn hil_tick(s: &mut HilSession, clock: &SimClock, t0: Duration) -> (Duration, TickReport, Sample) {
    let at = s.bus().inner().rig().next_tick();
    clock.advance_to(at);
    let r = s.tick(clock.now());
    let rig = s.bus().inner().rig();
    let (last, m_arm, ex) = (rig.last(), rig.plant().m_arm(), rig.plant().excitation());
    let smp = sample(
        (at - t0).as_secs_f64(),
        &r,
        s.controller().inner(),
        Some(&last),
        m_arm,
        ex,
    );
    (at - t0, r, smp)
}

/// What a run counts, period by period.
#[derive(Default)]
struct RunStats {
    ticks: u64,
    peak: f64,
    faults: u64,
    first_fault: Option<String>,
    frames_lost: u64,
}

impl RunStats {
    /// Count one period and log it (frames, then signals).
    fn period<B: CanBus>(
        &mut self,
        r: &TickReport,
        smp: &Sample,
        tap: &mut Tap<B, TAP_FRAMES>,
        log: Option<&mut sbw::can::log::thread::LogSender>,
        at: Duration,
        wait: bool,
    ) {
        match log {
            Some(tx) => {
                self.frames_lost += log_frames(tap, Some(&mut *tx), at, wait);
                log_sample(tx, at, smp, wait);
            }
            None => self.frames_lost += log_frames(tap, None, at, wait),
        }
        self.ticks += 1;
        self.peak = self.peak.max(smp.m_mot.abs());
        if let Some(f) = &r.fault {
            self.faults += 1;
            if self.first_fault.is_none() {
                self.first_fault = Some(f.to_string());
            }
        }
    }
}

/// `periods` periods of a virtual-bus session in simulated time, recorded;
/// the first fault (if any) stops nothing but is returned.
pub fn hil_trace(
    s: &mut HilSession,
    clock: &SimClock,
    periods: usize,
) -> (sim::Trace, Option<String>) {
    let mut trace = sim::Trace::with_capacity(periods);
    let mut fault = None;
    let t0 = s.bus().inner().rig().next_tick();
    for _ in 0..periods {
        let (_, r, smp) = hil_tick(s, clock, t0);
        if fault.is_none() {
            if let Some(f) = &r.fault {
                fault = Some(f.to_string());
            }
        }
        trace.push(&smp);
    }
    (trace, fault)
}

/// The log topics of `sbw run`: the simulator's signal topics (the
/// layout every reader of a simulated log knows, unchanged), then
/// `/latency` and `/supervisor` ([`period_topics`](super::period_topics)).
fn channels() -> Vec<Channel> {
    let mut c: Vec<Channel> = CHANNELS.iter().map(|(t, f)| Channel::new(t, f)).collect();
    c.push(period_topics::LATENCY);
    c.push(period_topics::SUPERVISOR);
    c
}

/// Push the period's `/latency` and `/supervisor` records (allocation-free,
/// fixed-size; `paced`: the tick and the clock time now, `None` in
/// simulated time, which then waits for room as [`log_sample`] does).
fn log_period_topics<B: CanBus, D: MotorDriver, C: Controller<f64>>(
    tx: &mut sbw::can::log::thread::LogSender,
    at: Duration,
    s: &Session<B, D, C>,
    paced: Option<(&Tick, Duration)>,
    wait: bool,
) {
    if wait {
        tx.wait_for_room(2);
    }
    let lat = period_topics::latency(paced, s.latency().last());
    tx.signal(at, CHANNELS.len(), &lat);
    tx.signal(
        at,
        CHANNELS.len() + 1,
        &period_topics::supervisor(s.supervisor()),
    );
}

/// Push one sample to the logger, topic by topic (allocation-free). A run
/// in simulated time (`wait`) waits for room rather than drop records.
fn log_sample(tx: &mut sbw::can::log::thread::LogSender, at: Duration, s: &Sample, wait: bool) {
    if wait {
        tx.wait_for_room(CHANNELS.len());
    }
    let v: [f64; N_SIGNALS] = s.values();
    let mut col = 0;
    for (ci, (_, fields)) in CHANNELS.iter().enumerate() {
        tx.signal(at, ci, &v[col..col + fields.len()]);
        col += fields.len();
    }
}

/// Hand the period's raw frames to the logger (`/can/tx`, `/can/rx`,
/// the bus log), or just forget them; returns how many did not fit the tap.
fn log_frames<B: CanBus>(
    tap: &mut Tap<B, TAP_FRAMES>,
    tx: Option<&mut sbw::can::log::thread::LogSender>,
    at: Duration,
    wait: bool,
) -> u64 {
    match tx {
        Some(tx) => {
            if wait {
                tx.wait_for_room(TAP_FRAMES);
            }
            tap.drain(|sent, f| {
                if sent {
                    tx.tx(at, f);
                } else {
                    tx.rx(at, f);
                }
            })
        }
        None => tap.drain(|_, _| {}),
    }
}

/// The longest `--flush-interval-ms` \[ms\] (one hour).
pub const MAX_FLUSH_INTERVAL_MS: f64 = 3_600_000.0;

/// `--flush-interval-ms N`: a finite number of milliseconds in
/// (0, [`MAX_FLUSH_INTERVAL_MS`]].
pub fn flush_interval(ms: f64) -> Result<Duration, Error> {
    if ms.is_finite() && ms > 0.0 && ms <= MAX_FLUSH_INTERVAL_MS {
        Ok(Duration::from_secs_f64(ms * 1e-3))
    } else {
        Err(format!(
            "--flush-interval-ms must be a number of milliseconds in (0, {MAX_FLUSH_INTERVAL_MS}], got {ms}"
        )
        .into())
    }
}

fn logger(
    out: Option<&Path>,
    canlog: Option<(&Path, &str)>,
    meta: &[(&str, String)],
    flush: Duration,
    fsync: bool,
    tap: Option<sbw::can::log::thread::RecordTap>,
) -> Result<Option<(sbw::can::log::thread::LogSender, Logger)>, Error> {
    if out.is_none() && canlog.is_none() && tap.is_none() {
        return Ok(None);
    }
    if let Some(path) = out {
        if !matches!(
            path.extension().and_then(|e| e.to_str()),
            Some("mcap" | "mf4")
        ) {
            return Err(format!("{}: `sbw run` logs to .mcap or .mf4", path.display()).into());
        }
    }
    let chans = channels();
    let mut cfg = LoggerConfig::new(&chans)
        .flush_interval(Some(flush))
        .fsync(fsync);
    if let Some(path) = out {
        cfg = cfg.mcap(path);
    }
    if let Some((path, iface)) = canlog {
        cfg = cfg.canlog(path, iface);
    }
    for (k, v) in meta {
        cfg = cfg.metadata(k, v.clone());
    }
    if let Some(tap) = tap {
        cfg = cfg.tap(tap);
    }
    let (tx, lg) = Logger::spawn(cfg)?;
    Ok(Some((tx, lg)))
}

/// Run `sbw run`.
pub fn run(args: &RunArgs) -> Result<(), Error> {
    if !(args.duration > 0.0 && args.duration <= 86_400.0) {
        return Err(format!("--duration must be in (0, 86400] s, got {}", args.duration).into());
    }
    let flush = flush_interval(args.flush_interval_ms)?;
    args.timing.check()?;
    let bus = parse_bus(&args.bus)?;
    let p = args.source.load()?;
    let kind = args.controller;
    let periods = (args.duration / p.ts).round() as u64;
    let safety_cfg = safety::safety(args.source.params.as_deref(), p.ts)?;
    // The arguments' own errors first, then the preflight: before a log
    // is created and anything enabled.
    if args.motor == DriveKind::ODrive {
        node(args.node_id)?;
    }
    if let Some(path) = &args.out {
        if !matches!(
            path.extension().and_then(|e| e.to_str()),
            Some("mcap" | "mf4")
        ) {
            return Err(format!("{}: `sbw run` logs to .mcap or .mf4", path.display()).into());
        }
    }
    if let Some(path) = &args.canlog {
        if sbw::can::log::canlog::CanLogFormat::from_path(path).is_none() {
            return Err(format!(
                "{}: --canlog writes .log (candump), .asc or .blf (Vector)",
                path.display()
            )
            .into());
        }
    }
    let verdict = safety::check(&p, kind, &args.preflight)?;
    let meta = [
        ("controller", kind.to_string()),
        ("bus", args.bus.clone()),
        ("motor", args.motor.name().to_string()),
        ("config", "impedance".to_string()),
        ("params_toml", p.to_toml()),
        ("sbw_version", env!("CARGO_PKG_VERSION").to_string()),
        ("preflight", verdict),
        (
            "safety_toml",
            sbw::core::params::safety_file::safety_to_toml(&safety_cfg),
        ),
    ];
    let iface = match &bus {
        BusSpec::Virtual => "vcan-virtual".to_string(),
        BusSpec::SocketCan(i) => i.clone(),
    };
    #[cfg(feature = "live")]
    let live = match &args.live {
        Some(addr) => {
            let (live, tap) = super::live::start(addr, &channels())?;
            println!(
                "live: serving the loop's channels on ws://{} (foxglove.sdk.v1)",
                live.addr
            );
            Some((live, tap))
        }
        None => None,
    };
    #[cfg(not(feature = "live"))]
    let live: Option<((), sbw::can::log::thread::RecordTap)> = None;
    let mut log = logger(
        args.out.as_deref(),
        args.canlog.as_deref().map(|p| (p, iface.as_str())),
        &meta,
        flush,
        args.fsync,
        live.as_ref().map(|(_, tap)| tap.clone()),
    )?;
    let mut st = RunStats::default();
    // The drive's measured command-to-effect latency (`sbw_can::latency`).
    let latency: Vec<(String, String)>;
    match bus {
        BusSpec::Virtual => {
            let (mut s, clock) = hil_session_with(
                &p,
                kind,
                args.motor,
                args.node_id,
                RIG_EXCITATION,
                args.seed,
                &args.timing,
                &safety_cfg,
            )?;
            let t0 = s.bus().inner().rig().next_tick();
            let clock_rt = RtClock::new();
            {
                let mut body = |tick: Option<&Tick>| {
                    let (at, r, smp) = hil_tick(&mut s, &clock, t0);
                    let wait = !args.realtime;
                    st.period(
                        &r,
                        &smp,
                        s.bus_mut(),
                        log.as_mut().map(|l| &mut l.0),
                        at,
                        wait,
                    );
                    if let Some((tx, _)) = log.as_mut() {
                        let paced = tick.map(|t| (t, clock_rt.now()));
                        log_period_topics(tx, at, &s, paced, wait);
                    }
                };
                if args.realtime {
                    let summary = paced(clock_rt, PERIOD, periods, |t| body(Some(t)))?;
                    println!("{summary}");
                } else {
                    let show = periods > 100_000 && std::io::stderr().is_terminal();
                    for k in 0..periods {
                        body(None);
                        if show && k % 20_000 == 0 {
                            eprint!("\r{} %", 100 * k / periods);
                        }
                    }
                    if show {
                        eprintln!("\r100 %");
                    }
                }
            }
            println!(
                "virtual bus, {:?} drive, {kind}: {} periods in simulated time{}",
                args.motor,
                st.ticks,
                if args.realtime {
                    " (paced at 1 kHz)"
                } else {
                    ""
                }
            );
            latency = s.latency().summary();
            s.stop()?;
        }
        BusSpec::SocketCan(iface) => {
            let mut bus = SocketCanBus::open(&iface)
                .map_err(|e| format!("socketcan:{iface}: cannot open: {e}"))?;
            // Receive every frame: the session sorts them by id and counts
            // the ones it does not know. (An empty filter list is the
            // kernel's drop-all, under which the host never sees the drive:
            // the cause of the bring-up failures of issue 17.)
            bus.set_filters(&[Filter::ACCEPT_ALL])
                .map_err(|e| format!("socketcan:{iface}: cannot set the receive filter: {e}"))?;
            let clock = RtClock::new();
            let h = safety::controller(&p, &Limits::default(), kind, &safety_cfg)?;
            let sensor = TorqueSensorConfig::DEFAULT;
            let mut s = Session::new(
                Tap::<_, TAP_FRAMES>::new(Census::<_, CENSUS_IDS>::new(bus)),
                host_driver(args.motor, args.node_id, &args.timing)?,
                h,
                args.timing.supervisor(),
                Some(sensor),
            )?;
            let t_up = clock.now();
            if let Err(e) = s.start(&clock) {
                // What the interface carried meanwhile tells a filter, a
                // wrong node id or a silent drive apart.
                let seen = s.bus().inner();
                return Err(format!(
                    "socketcan:{iface}: {e}; received on {iface} in {} ms of bring-up: {seen}",
                    (clock.now() - t_up).as_millis()
                )
                .into());
            }
            println!(
                "socketcan:{iface}: {} up in {} ms ({})",
                args.motor,
                (clock.now() - t_up).as_millis(),
                s.bus().inner()
            );
            let _ = s.bus_mut().drain(|_, _| {});
            s.bus_mut().inner_mut().clear();
            let t0 = clock.now();
            let mut sent = 0u64;
            let summary = paced(clock, PERIOD, periods, |tick| {
                let now = clock.now();
                let r = s.tick(now);
                let nan = (f64::NAN, f64::NAN);
                let smp = sample(
                    (now - t0).as_secs_f64(),
                    &r,
                    s.controller().inner(),
                    None,
                    f64::NAN,
                    nan,
                );
                sent += u64::from(r.sent.is_some());
                st.period(
                    &r,
                    &smp,
                    s.bus_mut(),
                    log.as_mut().map(|l| &mut l.0),
                    now - t0,
                    false,
                );
                if let Some((tx, _)) = log.as_mut() {
                    log_period_topics(tx, now - t0, &s, Some((tick, clock.now())), false);
                }
            })?;
            let elapsed = (clock.now() - t0).as_secs_f64();
            println!("{summary}");
            let counts = s.frame_counts();
            println!(
                "received {counts}; {:.0} frames/s in, {:.0} torque commands/s out",
                counts.received as f64 / elapsed,
                sent as f64 / elapsed
            );
            println!("received by id: {}", s.bus().inner());
            latency = s.latency().summary();
            s.stop()?;
        }
    }
    println!(
        "{} periods, peak |M_mot| {:.3} Nm, {} periods with a latched fault{}",
        st.ticks,
        st.peak,
        st.faults,
        st.first_fault
            .map(|f| format!(" (first: {f})"))
            .unwrap_or_default()
    );
    print_latency(&latency);
    if st.frames_lost > 0 {
        eprintln!(
            "warning: {} frames did not fit the per-period tap and were not logged",
            st.frames_lost
        );
    }
    if let Some((tx, lg)) = log {
        drop(tx);
        let stats = lg.finish_with(latency.clone())?;
        println!(
            "{}: {stats}",
            args.out
                .as_ref()
                .map(|p| p.display().to_string())
                .unwrap_or_default()
        );
    }
    #[cfg(feature = "live")]
    if let Some((live, _)) = live {
        live.report_and_stop();
    }
    Ok(())
}

/// The latency summary of [`sbw::can::latency::LatencyMeter::summary`]
/// as two lines of the run summary.
fn print_latency(summary: &[(String, String)]) {
    let get = |k: &str| {
        summary
            .iter()
            .find(|(key, _)| key == k)
            .map_or("", |(_, v)| v.as_str())
    };
    println!(
        "command-to-effect latency ({}): {} samples, p50 {} ms, p99 {} ms, max {} ms",
        get("latency_source"),
        get("latency_samples"),
        get("latency_p50_ms"),
        get("latency_p99_ms"),
        get("latency_max_ms")
    );
    println!(
        "  histogram [bucket from ms (100 µs wide): count]: {}",
        get("latency_histogram")
    );
}

/// `sbw virtual-wheel --bus socketcan:IFACE`: the simulated rig (plant,
/// driver, drive protocol, torque sensor) as a second process on a real
/// or virtual CAN interface, at 1 ms deadlines, for `sbw run` to drive.
#[derive(Args)]
pub struct VirtualWheelArgs {
    /// `socketcan:IFACE`.
    #[arg(long)]
    bus: String,
    /// The drive protocol to answer.
    #[arg(long, value_parser = motor_parser(MOTOR_HELP), default_value_t = DriveKind::SensoWheel)]
    motor: DriveKind,
    /// ODrive node id (0..=63).
    #[arg(long, default_value_t = 1)]
    node_id: u8,
    /// Run time [s].
    #[arg(long, default_value_t = 60.0, allow_negative_numbers = true)]
    duration: f64,
    #[command(flatten)]
    source: ParamSource,
    /// Seed of the driver and sensor noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// The drive's CAN watchdog [ms]: command silence after which it
    /// turns torque off with an error (default: SENSO-Wheel 10, ODrive
    /// 200). A slow host (an emulated guest) needs more.
    #[arg(long, value_name = "MS")]
    watchdog_ms: Option<u64>,
}

/// Run `sbw virtual-wheel`.
pub fn virtual_wheel(args: &VirtualWheelArgs) -> Result<(), Error> {
    if !(args.duration > 0.0 && args.duration <= 86_400.0) {
        return Err(format!("--duration must be in (0, 86400] s, got {}", args.duration).into());
    }
    let BusSpec::SocketCan(iface) = parse_bus(&args.bus)? else {
        return Err("--bus: `sbw virtual-wheel` runs on socketcan:IFACE (the virtual bus is in-process: use `sbw run --bus virtual`)".into());
    };
    if let Some(w) = args.watchdog_ms {
        if !(1..=MAX_TIMING_MS).contains(&w) {
            return Err(format!("--watchdog-ms must be in 1..={MAX_TIMING_MS} ms, got {w}").into());
        }
    }
    let p = args.source.load()?;
    let open = |what: &str| {
        SocketCanBus::open(&iface)
            .map_err(|e| format!("socketcan:{iface} ({what}): cannot open: {e}"))
    };
    let drive_bus = open("drive")?;
    let sensor_bus = open("torque sensor")?;
    let plant = PlantSim::new(
        &p,
        Config::Impedance,
        RIG_EXCITATION,
        args.seed,
        &Options::default(),
    )?;
    let sensor = VirtualTorqueSensor::new(TorqueSensorConfig::DEFAULT)?;
    let mut rig = Rig::new(
        plant,
        virtual_drive(
            args.motor,
            args.node_id,
            args.watchdog_ms.map(Duration::from_millis),
        )?,
        drive_bus,
        Some((sensor, sensor_bus)),
        Duration::from_millis(1),
        PlantStart::OnEnable,
    );
    let clock = RtClock::new();
    let t0 = clock.now();
    let periods = (args.duration / p.ts).round() as u64;
    // The protocol's name with a capital initial (`Sensowheel`, `Odrive`).
    let (first, rest) = args.motor.name().split_at(1);
    println!(
        "virtual {}{rest} on socketcan:{iface} for {} s",
        first.to_ascii_uppercase(),
        args.duration
    );
    let summary = paced(clock, PERIOD, periods, |_| rig.tick(clock.now() - t0))?;
    println!("{summary}");
    Ok(())
}
