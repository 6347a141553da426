//! `sbw analyze`: the margins/bandwidth table of every loop (arm none/rigid,
//! continuous and discrete with 0 and 1 samples of delay), the reproduction
//! table R1–R8, a JSON form (issue 4 §5 schema), a generated Markdown
//! report, and the sweeps of Figs. 4b, 4c, 5, 6 as CSV.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};
use sbw::analysis::bandwidth::{controller_bandwidth, loop_bandwidth_hz, Controller};
use sbw::analysis::calibrate::{self, Target};
use sbw::analysis::closedloop::{contact_margins, haptic_loop};
use sbw::analysis::loops::{Loop, LoopSpec};
use sbw::analysis::margins::{all_loop_margins, loop_margins, LoopMargins};
use sbw::analysis::{Arm, Domain};
use sbw::core::control::Kind;
use sbw::core::nalgebra::Complex;
use sbw::core::params::Params;

use super::{load_params, Error};

/// A figure sweep.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Sweep {
    /// Bandwidth vs J_arm, torque and position control.
    Fig4b,
    /// Contact (admittance) PM of L_d vs c_arm, with and without J_arm.
    Fig4c,
    /// Position bandwidth and PM over a K_p,theta x K_d,theta grid.
    Fig5,
    /// FRFs M_tb -> theta_mot, M_tb -> omega_mot and the reference haptic
    /// function of the three controllers.
    Fig6,
}

/// `sbw analyze …`
#[derive(Args, Debug)]
pub struct AnalyzeArgs {
    /// Parameter file (TOML).
    #[arg(long)]
    params: Option<PathBuf>,
    /// Built-in preset name (default `chugh2018`).
    #[arg(long)]
    preset: Option<String>,
    /// Print JSON instead of the tables.
    #[arg(long)]
    json: bool,
    /// Also write the reproduction report as Markdown to FILE.
    #[arg(long, value_name = "FILE")]
    markdown: Option<PathBuf>,
    /// Write a figure sweep as CSV (needs --out).
    #[arg(long, value_enum)]
    sweep: Option<Sweep>,
    /// Output file of --sweep.
    #[arg(long, value_name = "FILE.csv")]
    out: Option<PathBuf>,
}

/// Run `sbw analyze`.
pub fn run(a: &AnalyzeArgs) -> Result<(), Error> {
    let p = load_params(a.params.as_deref(), a.preset.as_deref())?;
    p.validate()?;
    if let Some(s) = a.sweep {
        let out = a.out.as_deref().ok_or("--sweep needs --out FILE.csv")?;
        let csv = sweep(&p, s)?;
        write(out, &csv)?;
        println!("wrote {}", out.display());
        return Ok(());
    }
    if a.out.is_some() {
        return Err("--out is only used with --sweep".into());
    }
    let loops = all_loop_margins(&p)?;
    let bws = bandwidths(&p)?;
    let targets = calibrate::targets(&p)?;
    if a.json {
        println!("{}", json(&p, &loops, &bws, &targets));
    } else {
        print!("{}", text(&loops, &bws, &targets));
    }
    if let Some(md) = &a.markdown {
        let name = match (&a.params, &a.preset) {
            (Some(f), _) => format!("--params {}", f.display()),
            (None, Some(n)) => format!("--preset {n}"),
            (None, None) => "--preset start".to_string(),
        };
        write(md, &markdown(&name, &p, &loops, &bws, &targets))?;
        if !a.json {
            println!("wrote {}", md.display());
        }
    }
    Ok(())
}

fn write(path: &Path, s: &str) -> Result<(), Error> {
    std::fs::write(path, s).map_err(|e| format!("cannot write {}: {e}", path.display()).into())
}

/// `(controller, arm, domain, delay, hz)`.
pub(crate) type Bw = (Controller, Arm, Domain, u32, Option<f64>);

const SETTINGS: [(Domain, u32); 3] = [
    (Domain::Continuous, 0),
    (Domain::Discrete, 0),
    (Domain::Discrete, 1),
];

pub(crate) fn bandwidths(p: &Params) -> Result<Vec<Bw>, Error> {
    let mut v = Vec::new();
    for c in [Controller::Torque, Controller::Position] {
        for arm in Arm::ALL {
            for (dom, d) in SETTINGS {
                let b = controller_bandwidth(p, c, arm, dom, d)?;
                v.push((c, arm, dom, d, b.hz));
            }
        }
    }
    Ok(v)
}

pub(super) fn opt(v: Option<f64>, prec: usize) -> String {
    match v {
        Some(x) if x.is_finite() => format!("{x:.prec$}"),
        Some(x) if x > 0.0 => "inf".into(),
        Some(_) => "-inf".into(),
        None => "-".into(),
    }
}

pub(super) fn setting(dom: Domain, d: u32) -> String {
    match dom {
        Domain::Continuous => "continuous".into(),
        Domain::Discrete => format!("discrete d{d}"),
    }
}

pub(crate) fn text(loops: &[LoopMargins], bws: &[Bw], targets: &[Target]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Loop margins (PM = min over gain crossovers; GM infinite where no phase crossover: -)"
    );
    s.push_str(&loop_table(loops, None));
    rest_of_text(s, bws, targets)
}

/// The margins table of `loops` (header and one row each); `arm_labels`
/// replaces the arm column (e.g. the `J_arm` of each row).
pub(super) fn loop_table(loops: &[LoopMargins], arm_labels: Option<&[String]>) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{:<11} {:<6} {:<14} {:>8} {:>9} {:>9} {:>10} {:>7}  crossings [Hz: PM deg]",
        "loop", "arm", "setting", "PM[deg]", "GMup[dB]", "GMlo[dB]", "wc[Hz]", "stable"
    );
    for (i, m) in loops.iter().enumerate() {
        let cr: Vec<String> = m
            .crossings
            .iter()
            .map(|c| format!("{:.2}: {:.1}", c.hz, c.pm_deg))
            .collect();
        let arm = arm_labels
            .and_then(|l| l.get(i).cloned())
            .unwrap_or_else(|| m.arm.name().to_string());
        let _ = writeln!(
            s,
            "{:<11} {:<6} {:<14} {:>8} {:>9} {:>9} {:>10} {:>7}  {}",
            m.name,
            arm,
            setting(m.domain, m.delay_samples),
            opt(m.pm_deg, 1),
            opt(m.gm_upper_db, 1),
            opt(m.gm_lower_db, 1),
            opt(m.crossover_hz, 2),
            m.stable,
            cr.join(", ")
        );
    }
    s
}

fn rest_of_text(mut s: String, bws: &[Bw], targets: &[Target]) -> String {
    let _ = writeln!(
        s,
        "\nController bandwidth (inner loop T = L/(1+L), -3 dB) [Hz]"
    );
    let _ = writeln!(
        s,
        "{:<9} {:<6} {:>11} {:>11} {:>11}",
        "controller", "arm", "continuous", "discrete d0", "discrete d1"
    );
    for chunk in bws.chunks(3) {
        let _ = writeln!(
            s,
            "{:<9} {:<6} {:>11} {:>11} {:>11}",
            chunk[0].0.name(),
            chunk[0].1.name(),
            opt(chunk[0].4, 2),
            opt(chunk[1].4, 2),
            opt(chunk[2].4, 2)
        );
    }
    let _ = writeln!(s, "\nReproduction (continuous design)");
    for t in targets {
        let _ = writeln!(s, "{} [{}]", t.id, if t.met { "met" } else { "NOT met" });
        let _ = writeln!(s, "  paper:      {}", t.paper);
        let _ = writeln!(s, "  reproduced: {}", t.reproduced);
        if !t.met {
            let _ = writeln!(s, "  why not:    {}", t.why_not);
        }
    }
    s
}

pub(super) fn num(x: f64) -> String {
    if x.is_finite() {
        format!("{x:?}")
    } else {
        "null".into()
    }
}

pub(super) fn num_opt(x: Option<f64>) -> String {
    x.map_or_else(|| "null".into(), num)
}

pub(super) fn jstr(s: &str) -> String {
    let mut o = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => o.push_str("\\\""),
            '\\' => o.push_str("\\\\"),
            '\n' => o.push_str("\\n"),
            c if (c as u32) < 0x20 => {
                let _ = write!(o, "\\u{:04x}", c as u32);
            }
            c => o.push(c),
        }
    }
    o.push('"');
    o
}

pub(super) fn list(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|x| num(*x)).collect();
    format!("[{}]", parts.join(", "))
}

pub(crate) fn json(p: &Params, loops: &[LoopMargins], bws: &[Bw], targets: &[Target]) -> String {
    let (pl, ar, r, g) = (&p.plant, &p.arm, &p.reference, &p.gains);
    let mut s = String::from("{\n");
    let _ = writeln!(
        s,
        "  \"params\": {{\"j_s\": {}, \"b_s\": {}, \"c_tb\": {}, \"k_tb\": {}, \"j_mot\": {}, \"b_mot\": {}, \"j_arm\": {}, \"c_arm\": {}, \"k_arm\": {}}},",
        num(pl.j_s), num(pl.b_s), num(pl.c_tb), num(pl.k_tb), num(pl.j_mot), num(pl.b_mot),
        num(ar.j_arm), num(ar.c_arm), num(ar.k_arm)
    );
    let _ = writeln!(
        s,
        "  \"reference\": {{\"num\": {}, \"den\": {}, \"omega_f\": {}, \"d_f\": {}}},",
        list(&r.num),
        list(&r.den),
        num(r.omega_f),
        num(r.d_f)
    );
    let _ = writeln!(s, "  \"ts\": {},", num(p.ts));
    let _ = writeln!(
        s,
        "  \"gains\": {{\"torque\": {{\"kp\": {}, \"ki\": {}}}, \"position\": {{\"kp\": {}, \"kd\": {}, \"ki\": {}, \"kd2\": {}}}}},",
        num(g.torque.kp), num(g.torque.ki), num(g.position.kp), num(g.position.kd),
        num(g.position.ki), num(g.position.kd2)
    );
    let rows: Vec<String> = loops
        .iter()
        .map(|m| format!("    {}", loop_json(m)))
        .collect();
    let _ = writeln!(s, "  \"loops\": [\n{}\n  ],", rows.join(",\n"));
    let rows: Vec<String> = bws
        .iter()
        .filter(|b| b.2 == Domain::Continuous)
        .map(|b| {
            format!(
                "    {{\"controller\": {}, \"arm\": {}, \"value\": {}}}",
                jstr(b.0.name()),
                jstr(b.1.name()),
                num_opt(b.4)
            )
        })
        .collect();
    let _ = writeln!(s, "  \"bandwidth_hz\": [\n{}\n  ],", rows.join(",\n"));
    let rows: Vec<String> = targets
        .iter()
        .map(|t| {
            format!(
                "    {{\"id\": {}, \"paper\": {}, \"reproduced\": {}, \"met\": {}}}",
                jstr(t.id),
                jstr(&t.paper),
                jstr(&t.reproduced),
                t.met
            )
        })
        .collect();
    let _ = writeln!(s, "  \"targets\": [\n{}\n  ]", rows.join(",\n"));
    s.push('}');
    s
}

/// One loop as the issue 4 §5 schema's `loops` entry.
pub(super) fn loop_json(m: &LoopMargins) -> String {
    let cr: Vec<String> = m
        .crossings
        .iter()
        .map(|c| format!("{{\"hz\": {}, \"pm_deg\": {}}}", num(c.hz), num(c.pm_deg)))
        .collect();
    format!(
        "{{\"name\": {}, \"arm\": {}, \"domain\": {}, \"delay_samples\": {}, \"pm_deg\": {}, \"gm_upper_db\": {}, \"gm_lower_db\": {}, \"crossover_hz\": {}, \"stable\": {}, \"crossings\": [{}]}}",
        jstr(m.name), jstr(m.arm.name()), jstr(m.domain.name()), m.delay_samples,
        num_opt(m.pm_deg), num_opt(m.gm_upper_db), num_opt(m.gm_lower_db),
        num_opt(m.crossover_hz), m.stable, cr.join(", ")
    )
}

fn md_cell(s: &str) -> String {
    s.replace('|', "\\|")
}

fn markdown(
    source: &str,
    p: &Params,
    loops: &[LoopMargins],
    bws: &[Bw],
    targets: &[Target],
) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Reproduction of Chugh et al. (2018), §III\n");
    let _ = writeln!(
        s,
        "<!-- GENERATED by `sbw analyze {source} --markdown <file>`; do not edit by hand. -->\n"
    );
    let _ = writeln!(
        s,
        "The paper publishes no plant, reference or gain values; the parameters below are \
         calibrated inside the SPEC §7 physical ranges (see `Params::chugh2018` and \
         `sbw_analysis::calibrate`). Targets are judged on the continuous design, as \
         the paper's analysis is continuous; the discrete implementation (ZOH plant, \
         T_s = {} s, 0 or 1 sample of command delay) is listed beside it.\n",
        p.ts
    );
    let met = targets.iter().filter(|t| t.met).count();
    let _ = writeln!(s, "## Targets ({met} of {} met)\n", targets.len());
    let _ = writeln!(s, "| target | paper | reproduced | met | why not |");
    let _ = writeln!(s, "|---|---|---|---|---|");
    for t in targets {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} |",
            t.id,
            md_cell(&t.paper),
            md_cell(&t.reproduced),
            if t.met { "yes" } else { "no" },
            md_cell(&t.why_not)
        );
    }
    let _ = writeln!(
        s,
        "\nR2 is judged on the magnitude of (10), as Fig. 6(c) plots it: the first frequency where |H| leaves 0 ± 1 dB lies in 2–3 Hz; R2 was not in the calibration objective. R8 is judged on the magnitude of ω_mot/M_tb against s·G_ref over the driver's excitation range 2–5 Hz (continuous design; `sbw demo` shows the same ordering in simulation); its phase and the 5–10 Hz band are listed but not judged. R9 (identification) is checked by `sbw identify`, not here.\n"
    );
    let _ = writeln!(s, "## Parameters\n");
    let (pl, ar, r, g) = (&p.plant, &p.arm, &p.reference, &p.gains);
    let _ = writeln!(s, "| parameter | value |\n|---|---|");
    for (k, v) in [
        ("J_s [kg m²]", pl.j_s),
        ("b_s [Nms/rad]", pl.b_s),
        ("c_tb [Nm/rad]", pl.c_tb),
        ("k_tb [Nms/rad]", pl.k_tb),
        ("J_mot [kg m²]", pl.j_mot),
        ("b_mot [Nms/rad]", pl.b_mot),
        ("J_arm [kg m²]", ar.j_arm),
        ("c_arm [Nm/rad]", ar.c_arm),
        ("k_arm [Nms/rad]", ar.k_arm),
        ("J_ref = a4/b2 [kg m²]", r.j_ref()),
        ("c_ref = a0/b0 [Nm/rad]", r.c_ref()),
        ("omega_f [rad/s]", r.omega_f),
        ("D_f", r.d_f),
        ("K_p,M", g.torque.kp),
        ("K_i,M [1/s]", g.torque.ki),
        ("K_p,theta [Nm/rad]", g.position.kp),
        ("K_d,theta [Nms/rad]", g.position.kd),
        ("K_i,theta [Nm/(rad s)]", g.position.ki),
        ("K_d2,theta [Nms²/rad]", g.position.kd2),
    ] {
        let _ = writeln!(s, "| {k} | {v:.6} |");
    }
    let _ = writeln!(s, "\nReference: num = {:?}, den = {:?}.\n", r.num, r.den);
    let _ = writeln!(s, "## Loop margins\n");
    let _ = writeln!(
        s,
        "PM: smallest over all gain crossovers (SPEC §5); GM `-`: no phase crossover (infinite).\n"
    );
    let _ = writeln!(
        s,
        "| loop | arm | setting | PM [deg] | GM up [dB] | GM low [dB] | crossover [Hz] | stable |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|");
    for m in loops {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} |",
            m.name,
            m.arm.name(),
            setting(m.domain, m.delay_samples),
            opt(m.pm_deg, 1),
            opt(m.gm_upper_db, 1),
            opt(m.gm_lower_db, 1),
            opt(m.crossover_hz, 2),
            if m.stable { "yes" } else { "**no**" }
        );
    }
    let _ = writeln!(s, "\n## Controller bandwidth [Hz]\n");
    let _ = writeln!(
        s,
        "| controller | arm | continuous | discrete d0 | discrete d1 |\n|---|---|---|---|---|"
    );
    for c in bws.chunks(3) {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} |",
            c[0].0.name(),
            c[0].1.name(),
            opt(c[0].4, 2),
            opt(c[1].4, 2),
            opt(c[2].4, 2)
        );
    }
    s
}

fn csv_num(x: f64) -> String {
    if x.is_finite() {
        format!("{x}")
    } else {
        "nan".into()
    }
}

fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| a + (b - a) * i as f64 / (n - 1) as f64)
        .collect()
}

/// The CSV of a sweep (columns in the first line).
fn sweep(p: &Params, s: Sweep) -> Result<String, Error> {
    let mut o = String::new();
    match s {
        Sweep::Fig4b => {
            o.push_str("j_arm,torque_bw_hz,position_bw_hz\n");
            for j in linspace(0.0, 0.15, 31) {
                let mut q = *p;
                q.arm.j_arm = j;
                let b = |l| -> Result<f64, Error> {
                    let spec = LoopSpec::new(l, Arm::Rigid, Domain::Continuous, 0);
                    Ok(loop_bandwidth_hz(&q, &spec)?.unwrap_or(f64::NAN))
                };
                let _ = writeln!(
                    o,
                    "{},{},{}",
                    csv_num(j),
                    csv_num(b(Loop::InM)?),
                    csv_num(b(Loop::InTheta)?)
                );
            }
        }
        Sweep::Fig4c => {
            o.push_str("c_arm");
            for k in Kind::ALL {
                for arm in Arm::ALL {
                    let _ = write!(o, ",{}_pm_{}_deg", k.name(), arm.name());
                }
            }
            o.push('\n');
            for c in linspace(0.0, 100.0, 21) {
                let mut q = *p;
                q.arm.c_arm = c;
                let _ = write!(o, "{}", csv_num(c));
                for k in Kind::ALL {
                    for arm in Arm::ALL {
                        let m = contact_margins(&q, k, arm)?;
                        let _ = write!(o, ",{}", csv_num(m.pm_deg.unwrap_or(f64::INFINITY)));
                    }
                }
                o.push('\n');
            }
        }
        Sweep::Fig5 => {
            o.push_str("kp,kd,bw_none_hz,bw_rigid_hz,pm_none_deg,pm_rigid_deg\n");
            for kp in linspace(10.0, 100.0, 10) {
                for kd in linspace(0.5, 5.0, 10) {
                    let mut q = *p;
                    q.gains.position.kp = kp;
                    q.gains.position.kd = kd;
                    q.gains.position.ki = 0.0;
                    q.gains.position.kd2 = 0.0;
                    let _ = write!(o, "{},{}", csv_num(kp), csv_num(kd));
                    let mut pms = Vec::new();
                    for arm in Arm::ALL {
                        let spec = LoopSpec::new(Loop::InTheta, arm, Domain::Continuous, 0);
                        let _ = write!(
                            o,
                            ",{}",
                            csv_num(loop_bandwidth_hz(&q, &spec)?.unwrap_or(f64::NAN))
                        );
                        pms.push(loop_margins(&q, &spec)?.pm_deg.unwrap_or(f64::INFINITY));
                    }
                    let _ = writeln!(o, ",{},{}", csv_num(pms[0]), csv_num(pms[1]));
                }
            }
        }
        Sweep::Fig6 => {
            o.push_str("hz,controller,theta_per_m_tb_db,theta_per_m_tb_deg,omega_per_m_tb_db,omega_per_m_tb_deg,haptic_db,haptic_deg,g_ref_db,g_ref_deg,s_g_ref_db,s_g_ref_deg\n");
            let hz: Vec<f64> = (0..121)
                .map(|i| 10f64.powf(-1.0 + 3.0 * i as f64 / 120.0))
                .collect();
            let gref = sbw::analysis::blocks::g_ref(p, Domain::Continuous)?;
            for k in Kind::ALL {
                let hl = haptic_loop(p, k, Arm::Rigid, Domain::Continuous, 0)?;
                for &f in &hz {
                    let w = 2.0 * std::f64::consts::PI * f;
                    let t = hl.tracking(w)?;
                    let g = gref.freqresp_siso(w)?;
                    let sg = g * Complex::new(0.0, w);
                    let db = |c: Complex<f64>| 20.0 * c.norm().log10();
                    let deg = |c: Complex<f64>| c.arg().to_degrees();
                    let _ = writeln!(
                        o,
                        "{},{},{},{},{},{},{},{},{},{},{},{}",
                        csv_num(f),
                        k.name(),
                        csv_num(db(t.theta_per_m_tb)),
                        csv_num(deg(t.theta_per_m_tb)),
                        csv_num(db(t.omega_per_m_tb)),
                        csv_num(deg(t.omega_per_m_tb)),
                        csv_num(db(t.haptic)),
                        csv_num(deg(t.haptic)),
                        csv_num(db(g)),
                        csv_num(deg(g)),
                        csv_num(db(sg)),
                        csv_num(deg(sg)),
                    );
                }
            }
        }
    }
    Ok(o)
}
