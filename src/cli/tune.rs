//! `sbw tune`: gain design of the torque or position controller to a
//! worst-case inner-loop phase margin and bandwidth over the arm grid
//! (`sbw_analysis::tune`). Prints the gains and the verified margins
//! table (the table of `sbw analyze`), or the infeasibility report with the
//! closest reachable design; `--json` for a machine-readable form
//! ([`TuneJson`], written by serde_json); `--out` writes the tuned
//! parameter set as TOML (loadable by `--params`).
//!
//! Exit codes: 0 tuned, 2 infeasible (nothing written to `--out`), 1 any
//! other error (bad request, unreadable parameters, …).

use std::fmt::Write as _;
use std::path::PathBuf;

use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
use clap::{Args, ValueEnum};
use sbw::analysis::bandwidth::Controller;
use sbw::analysis::tune::{self, BoundPolicy, Design, Kd2Rule, KiRule, Outcome, Report, Request};
use serde::{Serialize, Serializer};

use super::analyze::{loop_table, opt, setting, LoopJson};
use super::{load_params, Error};

/// `--controller`: the names [`Controller`] parses (`FromStr`), each with
/// its help line.
fn controller_parser() -> impl TypedValueParser<Value = Controller> {
    PossibleValuesParser::new([
        PossibleValue::new(Controller::Torque.name()).help("Torque control (13): K_p,M, K_i,M"),
        PossibleValue::new(Controller::Position.name())
            .help("Position control (29): K_p,theta, K_d,theta (K_i, K_d2 by rule)"),
    ])
    .try_map(|s| s.parse::<Controller>())
}

/// Continuous design or discrete implementation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum DomainArg {
    /// The continuous design.
    Continuous,
    /// ZOH plant at T_s, with --delay samples of command delay.
    Discrete,
}

/// Which analytic bounds are enforced.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum BoundsArg {
    /// (21), (36), (38) enforced, (23) reported.
    Enforce,
    /// Also the sufficient condition (23).
    EnforceAll,
    /// Report only.
    Report,
}

/// `sbw tune …`
#[derive(Args, Debug)]
pub struct TuneArgs {
    /// Controller to tune.
    #[arg(long, value_parser = controller_parser())]
    controller: Controller,
    /// Worst-case inner-loop phase margin [deg] (default: the paper's, 35
    /// torque / 42 position).
    #[arg(long, value_name = "DEG")]
    pm: Option<f64>,
    /// Worst-case inner-loop bandwidth [Hz] (default: 12 torque / 5
    /// position).
    #[arg(long, value_name = "HZ")]
    bandwidth: Option<f64>,
    /// Continuous design or discrete implementation.
    #[arg(long, value_enum, default_value = "continuous")]
    domain: DomainArg,
    /// Samples of command delay (discrete only).
    #[arg(long, default_value_t = 0, value_name = "N")]
    delay: u32,
    /// Parameter file (TOML).
    #[arg(long)]
    params: Option<PathBuf>,
    /// Built-in preset name (default `start`).
    #[arg(long)]
    preset: Option<String>,
    /// Analytic bounds to enforce.
    #[arg(long, value_enum, default_value = "enforce")]
    bounds: BoundsArg,
    /// Minimum outer-loop (L_o_M / L_o_theta) PM over the J_arm grid [deg]
    /// (default: stability only).
    #[arg(long, value_name = "DEG")]
    min_outer_pm: Option<f64>,
    /// Position: K_i,theta as this fraction of the (36) bound.
    #[arg(long, value_name = "F")]
    ki_fraction: Option<f64>,
    /// Position: K_d2,theta as this fraction of J_sys.
    #[arg(long, value_name = "F")]
    kd2_fraction: Option<f64>,
    /// Print JSON instead of the tables.
    #[arg(long)]
    json: bool,
    /// Write the tuned parameters as TOML to FILE.
    #[arg(long, value_name = "FILE.toml")]
    out: Option<PathBuf>,
}

/// How `sbw tune` ended (errors aside).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// The request is met.
    Tuned,
    /// It is not (exit code 2).
    Infeasible,
}

fn request(a: &TuneArgs) -> Result<Request, Error> {
    let c = a.controller;
    let paper = Request::paper(c);
    let mut r = Request::new(
        c,
        a.pm.unwrap_or(paper.pm_deg),
        a.bandwidth.unwrap_or(paper.bandwidth_hz),
    );
    if a.domain == DomainArg::Discrete {
        r = r.discrete(a.delay);
    } else if a.delay != 0 {
        return Err("--delay needs --domain discrete".into());
    }
    r.bounds = match a.bounds {
        BoundsArg::Enforce => BoundPolicy::Enforce,
        BoundsArg::EnforceAll => BoundPolicy::EnforceAll,
        BoundsArg::Report => BoundPolicy::Report,
    };
    r.min_outer_pm_deg = a.min_outer_pm;
    if c == Controller::Torque && (a.ki_fraction.is_some() || a.kd2_fraction.is_some()) {
        return Err("--ki-fraction and --kd2-fraction apply to --controller position".into());
    }
    if let Some(f) = a.ki_fraction {
        r.position.ki = KiRule::Bound36Fraction(f);
    }
    if let Some(f) = a.kd2_fraction {
        r.position.kd2 = Kd2Rule::InertiaFraction(f);
    }
    Ok(r)
}

/// Run `sbw tune`.
pub fn run(a: &TuneArgs) -> Result<Status, Error> {
    let p = load_params(a.params.as_deref(), a.preset.as_deref())?;
    p.validate()?;
    let req = request(a)?;
    let outcome = tune::tune(&p, &req)?;
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&TuneJson::new(&req, &outcome))?
        );
    } else {
        print!("{}", text(&req, &outcome));
    }
    match outcome {
        Outcome::Tuned(d) => {
            if let Some(out) = &a.out {
                d.params.save(out)?;
                if !a.json {
                    println!("wrote {}", out.display());
                }
            }
            Ok(Status::Tuned)
        }
        Outcome::Infeasible { .. } => Ok(Status::Infeasible),
    }
}

fn gain_names(c: Controller) -> &'static [&'static str] {
    match c {
        Controller::Torque => &["kp", "ki"],
        Controller::Position => &["kp", "kd", "ki", "kd2"],
    }
}

fn design_text(s: &mut String, req: &Request, d: &Design) {
    let c = req.controller;
    let g = tune::gains(&d.params, c);
    let labels = match c {
        Controller::Torque => ["K_p,M", "K_i,M [1/s]", "", ""],
        Controller::Position => [
            "K_p,theta [Nm/rad]",
            "K_d,theta [Nms/rad]",
            "K_i,theta [Nm/(rad s)]",
            "K_d2,theta [Nms^2/rad]",
        ],
    };
    for (l, v) in labels.iter().zip(&g) {
        let _ = writeln!(s, "  {l:<24} {v:.6}");
    }
    let r = &d.report;
    let (pm, bw) = (r.worst_pm(), r.worst_bandwidth());
    let _ = writeln!(
        s,
        "  worst case: PM {} deg (J_arm {}), bandwidth {} Hz (J_arm {}); outer PM {} deg; contact PM {} deg; all stable: {}; enforced bounds hold: {}",
        opt(pm.map(|x| x.0), 2),
        opt(pm.map(|x| x.1), 4),
        opt(bw.map(|x| x.0), 3),
        opt(bw.map(|x| x.1), 4),
        opt(r.worst_outer_pm().map(|x| x.0), 1),
        opt(r.worst_contact_pm().map(|x| x.0), 1),
        r.all_stable(),
        r.bounds_hold()
    );
    let mut loops = Vec::new();
    let mut labels = Vec::new();
    for cse in &r.cases {
        for m in [&cse.inner, &cse.outer] {
            loops.push(m.clone());
            labels.push(format!("{:.4}", cse.j_arm));
        }
    }
    let _ = writeln!(
        s,
        "\nLoop margins per J_arm [kg m^2] ({}; PM = min over gain crossovers; GM -: infinite)",
        setting(r.domain, r.delay_samples)
    );
    // The arm column of the shared table carries J_arm here.
    s.push_str(&loop_table(&loops, Some(&labels)).replacen("arm   ", "J_arm ", 1));
    let _ = writeln!(
        s,
        "\n{:<8} {:>14} {:>20}",
        "J_arm", "bandwidth[Hz]", "contact PM min[deg]"
    );
    for cse in &r.cases {
        let cpm = cse
            .contact
            .iter()
            .filter_map(|k| k.pm_deg)
            .min_by(f64::total_cmp);
        let _ = writeln!(
            s,
            "{:<8.4} {:>14} {:>20}",
            cse.j_arm,
            opt(cse.bandwidth_hz, 3),
            opt(cpm, 1)
        );
    }
    let _ = writeln!(s, "\nBounds");
    for b in &r.bounds {
        let _ = writeln!(
            s,
            "  ({}) J_arm {:.4}: {} = {:.5} vs {:?}: {}{}",
            b.equation,
            b.j_arm,
            b.parameter,
            b.value,
            b.limits,
            if b.holds { "holds" } else { "FAILS" },
            if b.enforced { "" } else { " (reported)" }
        );
    }
}

fn text(req: &Request, o: &Outcome) -> String {
    let mut s = String::new();
    let c = req.controller;
    let _ = writeln!(
        s,
        "Request: {} control, worst-case inner PM {:.2} deg, bandwidth {:.3} Hz ({})",
        c.name(),
        req.pm_deg,
        req.bandwidth_hz,
        setting(req.domain, req.delay_samples)
    );
    match o {
        Outcome::Tuned(d) => {
            let _ = writeln!(s, "Tuned gains:");
            design_text(&mut s, req, d);
        }
        Outcome::Infeasible { closest, reason } => {
            let _ = writeln!(s, "INFEASIBLE: {reason}");
            match closest {
                Some(d) => {
                    let _ = writeln!(s, "Closest reachable design:");
                    design_text(&mut s, req, d);
                }
                None => {
                    let _ = writeln!(s, "No admissible design to report.");
                }
            }
        }
    }
    s
}

/// The gains of a design as a JSON object, in [`gain_names`] order.
struct GainsJson(Vec<(&'static str, f64)>);

impl Serialize for GainsJson {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_map(self.0.iter().copied())
    }
}

#[derive(Serialize)]
struct ContactJson {
    c_arm: f64,
    pm_deg: Option<f64>,
    stable: bool,
}

#[derive(Serialize)]
struct CaseJson {
    j_arm: f64,
    bandwidth_hz: Option<f64>,
    inner: LoopJson,
    outer: LoopJson,
    contact: Vec<ContactJson>,
}

#[derive(Serialize)]
struct BoundJson<'a> {
    equation: u8,
    j_arm: f64,
    parameter: &'static str,
    value: f64,
    limits: &'a [f64],
    holds: bool,
    enforced: bool,
}

/// A verified design in `--json`.
#[derive(Serialize)]
struct DesignJson<'a> {
    gains: GainsJson,
    worst_pm_deg: Option<f64>,
    worst_pm_j_arm: Option<f64>,
    worst_bandwidth_hz: Option<f64>,
    worst_bandwidth_j_arm: Option<f64>,
    worst_outer_pm_deg: Option<f64>,
    worst_contact_pm_deg: Option<f64>,
    all_stable: bool,
    bounds_hold: bool,
    cases: Vec<CaseJson>,
    bounds: Vec<BoundJson<'a>>,
}

impl<'a> DesignJson<'a> {
    fn new(req: &Request, d: &'a Design) -> Self {
        let r: &Report = &d.report;
        let g = tune::gains(&d.params, req.controller);
        let (pm, bw) = (r.worst_pm(), r.worst_bandwidth());
        DesignJson {
            gains: GainsJson(gain_names(req.controller).iter().copied().zip(g).collect()),
            worst_pm_deg: pm.map(|x| x.0),
            worst_pm_j_arm: pm.map(|x| x.1),
            worst_bandwidth_hz: bw.map(|x| x.0),
            worst_bandwidth_j_arm: bw.map(|x| x.1),
            worst_outer_pm_deg: r.worst_outer_pm().map(|x| x.0),
            worst_contact_pm_deg: r.worst_contact_pm().map(|x| x.0),
            all_stable: r.all_stable(),
            bounds_hold: r.bounds_hold(),
            cases: r
                .cases
                .iter()
                .map(|c| CaseJson {
                    j_arm: c.j_arm,
                    bandwidth_hz: c.bandwidth_hz,
                    inner: LoopJson::from(&c.inner),
                    outer: LoopJson::from(&c.outer),
                    contact: c
                        .contact
                        .iter()
                        .map(|k| ContactJson {
                            c_arm: k.c_arm,
                            pm_deg: k.pm_deg,
                            stable: k.stable,
                        })
                        .collect(),
                })
                .collect(),
            bounds: r
                .bounds
                .iter()
                .map(|b| BoundJson {
                    equation: b.equation,
                    j_arm: b.j_arm,
                    parameter: b.parameter,
                    value: b.value,
                    limits: &b.limits,
                    holds: b.holds,
                    enforced: b.enforced,
                })
                .collect(),
        }
    }
}

#[derive(Serialize)]
struct RequestJson {
    pm_deg: f64,
    bandwidth_hz: f64,
}

/// The `--json` document: the status, the request and the design (the
/// tuned one, or the closest reachable one when infeasible; `null` when
/// there is none). serde_json writes a non-finite number as `null`.
#[derive(Serialize)]
pub struct TuneJson<'a> {
    status: &'static str,
    reason: Option<&'a str>,
    controller: &'static str,
    domain: &'static str,
    delay_samples: u32,
    request: RequestJson,
    design: Option<DesignJson<'a>>,
}

impl<'a> TuneJson<'a> {
    fn new(req: &Request, o: &'a Outcome) -> Self {
        let (status, reason, design) = match o {
            Outcome::Tuned(d) => ("tuned", None, Some(&**d)),
            Outcome::Infeasible { closest, reason } => {
                ("infeasible", Some(reason.as_str()), closest.as_deref())
            }
        };
        TuneJson {
            status,
            reason,
            controller: req.controller.name(),
            domain: req.domain.name(),
            delay_samples: req.delay_samples,
            request: RequestJson {
                pm_deg: req.pm_deg,
                bandwidth_hz: req.bandwidth_hz,
            },
            design: design.map(|d| DesignJson::new(req, d)),
        }
    }
}
