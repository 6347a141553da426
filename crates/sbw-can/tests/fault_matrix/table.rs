//! The generated tables: the matrix (one row per fault and drive, one
//! column per moment), the moments' state at the injection, and one row
//! per run for the details.

use std::fmt::Write as _;

use sbw_can::driver::DriveKind;

use crate::catalogue::Expect;
use crate::moment::Moment;
use crate::run::{Cell, References};

pub struct Row {
    pub fault: String,
    pub drive: DriveKind,
    pub expected: &'static str,
    pub cells: Vec<Cell>,
}

fn ms(v: Option<u64>) -> String {
    v.map_or("—".into(), |x| format!("{x} ms"))
}

/// One moment's cell: detected · safe state · peak torque (the fault-free
/// run's peak in the same window).
fn cell(c: &Cell) -> String {
    let peak = format!("peak {:.2} Nm (fault-free {:.2})", c.peak, c.ref_peak);
    let mut s = match (&c.expect, &c.detected) {
        (Expect::Tolerated, None) => format!(
            "no fault · {peak} · step {:.2} Nm (fault-free {:.2})",
            c.step, c.ref_step
        ),
        (Expect::Unsupervised, None) => format!(
            "**not detected** · {peak} · step {:.2} Nm (fault-free {:.2})",
            c.step, c.ref_step
        ),
        (Expect::Unsupervised, Some((at, _))) => {
            format!("consequence at {at} ms · safe {} · {peak}", ms(c.safe))
        }
        (Expect::ToleratedOrDetected { .. }, None) => format!(
            "no fault · {peak} · step {:.2} Nm (fault-free {:.2})",
            c.step, c.ref_step
        ),
        (Expect::ToleratedOrDetected { .. }, Some((at, _))) => format!(
            "limit cycle from {} · latched {at} ms · safe {} · {peak}",
            ms(c.onset),
            ms(c.safe)
        ),
        (_, Some((at, _))) => format!("{at} ms · safe {} · {peak}", ms(c.safe)),
        (Expect::Trips { .. }, None) => format!("— · {peak}"),
    };
    if !c.ok() {
        s.push_str(" **FAIL**");
    }
    s
}

/// The distinct values of `f` over the cells, each with the moments it
/// holds for when they differ.
fn per_moment(cells: &[Cell], f: impl Fn(&Cell) -> String) -> String {
    let mut groups: Vec<(String, Vec<Moment>)> = Vec::new();
    for c in cells {
        let v = f(c);
        if v.is_empty() {
            continue;
        }
        match groups.iter_mut().find(|(x, _)| *x == v) {
            Some((_, ms)) => ms.push(c.moment),
            None => groups.push((v, vec![c.moment])),
        }
    }
    if groups.len() == 1 {
        return groups.remove(0).0;
    }
    groups
        .iter()
        .map(|(v, ms)| {
            let names = match ms.as_slice() {
                [Moment::Steady, Moment::Manoeuvre] => "position control".to_string(),
                [Moment::Switch, Moment::FadeIn] => "torque control (switch moments)".to_string(),
                _ => ms.iter().map(|m| m.title()).collect::<Vec<_>>().join(", "),
            };
            format!("{names}: {v}")
        })
        .collect::<Vec<_>>()
        .join("; ")
}

/// What the table shows that needs saying.
pub const NOTES: &str = "Notes:\n\n\
* **Late frames.** The supervisor checks that frames come, not when they were sent: CAN frames carry \
no time stamp and the E2E counter only orders them. A constant delay shorter than the timeouts (3 periods) \
leaves every frame fresh, and the loop runs with that much more delay. Position control takes one more \
period on its motor angle (its delay margin is about 2 ms: L_in_θ, 60° at 83 Hz, in docs/reproduction.md), \
and two on the torque sensor, which feeds only its reference; the torque loop takes none (L_in_M 22° at \
96 Hz, L_o_M 7° at 134 Hz). Beyond the margin the loop falls into a limit cycle at ±M_max with steps of up \
to 15 Nm per period, which every frame check passes; the controllers' limit-cycle monitor \
(`sbw_core::control::limit_cycle`: M_mot or M_tb above 60 Hz beyond 3.0 / 4.5 Nm RMS for 30 ms) latches \
it (`controller fault: m_mot limit cycle (sustained oscillation)`) and the supervisor ramps to zero. \
\"limit cycle from\": the onset, the first period whose step exceeds the fault-free run's largest plus *m*; \
asserted: latched within 100 ms of it. A delay of 3 periods or more leaves 3 periods without a frame at its \
onset and trips the timeouts at 2 ms (the 5, 10 and 20 ms rows). The first millisecond of command delay \
costs nothing: the drive reads a command at its next 1 ms cycle anyway.\n\
* **Torque sensor stuck at a plausible value** (valid counter and CRC): caught by the frozen-M_tb check \
(`sbw_can::supervisor`, module docs) once the motor has turned 0.05 rad and the command spanned 1 Nm, so \
its detection time depends on how fast the driver turns (the moments turn at 0.9–1.2 rad/s). A driver \
holding the wheel still is not protected and need not be: the stuck value is then the true one. Without \
the check, position control holds the angle the stuck value gives and the torque rises against the \
driver to M_max.\n\
* **At a controller switch**, a fault detected in the switch's own period refuses the switch: those cells \
run on position control.\n";

pub fn matrix(rows: &[Row], refs: &mut References) -> String {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "The loop: the `chugh2018` preset (the `sbw` default), position control, the rig's 0.03 Nm \
         command quantum, hands on (arm impedance), over the virtual bus; simulated time, 1 ms periods. \
         The moments:\n"
    );
    let _ = writeln!(md, "| moment | the driver | controller | at the injection: M_mot, ω_mot (SENSO-Wheel / ODrive) |");
    let _ = writeln!(md, "|---|---|---|---|");
    for m in Moment::ALL {
        let at = [DriveKind::SensoWheel, DriveKind::ODrive].map(|d| {
            let r = refs.get(d, m).at_injection;
            format!("{:+.2} Nm, {:+.2} rad/s", r.0, r.1)
        });
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} / {} |",
            m.title(),
            m.driver(),
            m.controller(),
            at[0],
            at[1]
        );
    }
    let _ = writeln!(md);
    let _ = writeln!(
        md,
        "Each run is compared with the fault-free run of the same moment. A cell: detection time, counted \
         from the period in which the first faulty or missing frame was due · safe-state time (from then on \
         the torque the drive applies is exactly 0 and the drive disabled) · peak |M_mot| applied from the \
         injection to the safe state (600 ms when there is none) with the fault-free run's peak over the same \
         window · step: the largest change of M_mot from one period to the next. \"consequence\": a fault \
         latched by an effect of the fault, not by a check for it.\n"
    );
    let _ = writeln!(
        md,
        "Bounds, asserted for every cell: *m* is the margin for a held or late sample's kick, {} Nm under \
         position control and {} Nm under torque control (the switch moments); *ramp* is the detection time \
         plus |M_mot| / 100 Nm/s, two periods, and any delay the fault puts on the commands; on a dead bus the \
         drive's own watchdog (SENSO-Wheel 10 ms, ODrive 200 ms) plus two periods. A tripped fault must also \
         stay latched after its cause went away, and only a reset and a new bring-up restart the loop \
         (\"state after; reset\").\n",
        Moment::Steady.peak_margin(),
        Moment::Switch.peak_margin()
    );
    let mut head = String::from("| fault | drive | expected | bound |");
    let mut rule = String::from("|---|---|---|---|");
    for m in Moment::ALL {
        let _ = write!(head, " {} |", m.title());
        rule.push_str("---|");
    }
    head.push_str(" state after; reset | result |");
    rule.push_str("---|---|");
    let _ = writeln!(md, "{head}\n{rule}");
    for r in rows {
        let fails: Vec<String> = r
            .cells
            .iter()
            .filter(|c| !c.ok())
            .map(|c| format!("{}: {}", c.moment.title(), c.errs.join(", ")))
            .collect();
        let _ = write!(
            md,
            "| {} | {} | {} | {} |",
            r.fault,
            r.drive,
            r.expected,
            per_moment(&r.cells, |c| c.bound.clone())
        );
        for c in &r.cells {
            let _ = write!(md, " {} |", cell(c));
        }
        let _ = writeln!(
            md,
            " {} | {} |",
            per_moment(&r.cells, |c| {
                if c.after.is_empty() {
                    c.end.clone()
                } else {
                    format!("{}; {}", c.end, c.after)
                }
            }),
            if fails.is_empty() {
                "ok".to_string()
            } else {
                format!("**FAIL**: {}", fails.join("; "))
            }
        );
    }
    md
}

/// One line per run, with the reason that latched.
pub fn details(rows: &[Row]) -> String {
    let mut md = String::from(
        "| fault | drive | moment | detected | reason | safe state | peak [Nm] | fault-free peak [Nm] | step [Nm] | fault-free step [Nm] | largest difference [Nm] | ramp from [Nm] | result |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        for c in &r.cells {
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} | {} | {} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:+.2} | {} |",
                r.fault,
                r.drive,
                c.moment.title(),
                ms(c.detected.as_ref().map(|d| d.0)),
                c.detected.as_ref().map_or("—", |d| d.1.as_str()),
                ms(c.safe),
                c.peak,
                c.ref_peak,
                c.step,
                c.ref_step,
                c.dev,
                c.m_det,
                if c.ok() {
                    "ok".to_string()
                } else {
                    format!("**FAIL**: {}", c.errs.join("; "))
                }
            );
        }
    }
    md
}
