//! The fault-injection matrix: every fault, on both drives where it
//! applies, injected into a running closed loop over the virtual bus at
//! each of four moments (`moment`): the driver holding the wheel still,
//! mid-manoeuvre, and during a controller switch (in its period and 5 ms
//! into its fade-in). The loop is the default preset (`chugh2018`),
//! position control, the rig's 0.03 Nm quantum (`bench`).
//!
//! Every run is compared with the fault-free run of the same moment, period
//! by period, and asserts its cell's bound (`catalogue`, `run`), with a
//! margin *m* for the kick of a held or late sample (1 Nm under position
//! control, 2.5 Nm under torque control: `Moment::peak_margin`):
//!
//! * **trips**: the reason latched, the detection time against the stated
//!   bound, the safe state (motor torque exactly zero at the drive and the
//!   drive disabled) within the ramp's time, the peak torque until then no
//!   more than the fault-free run's in the same window plus *m*, the fault
//!   latched after the cause went away, and only an explicit reset (and a
//!   new bring-up) restarting the loop;
//! * **tolerated**: no fault, and the peak torque and its largest change
//!   per period no more than the fault-free run's plus *m*;
//! * **unsupervised**: nothing in the supervisor looks at it (frames that
//!   arrive late but regularly, beyond a controller's delay margin; the
//!   host's commands late): the torque stays within M_max, and a fault that
//!   latches as a consequence still reaches the safe state in time and
//!   stays latched. The table says what happened.
//!
//! The tables are written to `target/tmp/fault_reactions.md` (the matrix
//! and its notes; `scripts/reliability_report.py` puts it into
//! docs/reliability.md) and `target/tmp/fault_reactions_runs.md` (one line
//! per run), and printed.
//!
//! Times are simulated, in 1 ms periods, counted from the period in which
//! the first faulty (or missing) frame was due (0 = detected in that very
//! period). The torque is the one the virtual drive applies to the motor,
//! not what the host believes it sent.

mod bench;
mod catalogue;
mod moment;
mod run;
mod table;

use std::fmt::Write as _;

use sbw_can::clock::Clock;
use sbw_can::driver::{DriveError, DriveKind, ODriveConfig, SensoWheelConfig};
use sbw_can::hil::VirtualDrive;

use bench::{node, Bench, NODE};
use moment::Moment;
use run::References;
use table::Row;

/// A drive that never answers: bring-up fails with the node named, after
/// the stated timeout (before any moment: the loop never runs).
fn bring_up_rows() -> String {
    let mut md = String::from(
        "| fault | drive | expected | bound | detected | result |\n|---|---|---|---|---|---|\n",
    );
    let mut failed = Vec::new();
    for (d, bound) in [
        (
            DriveKind::SensoWheel,
            SensoWheelConfig::default().bring_up_timeout,
        ),
        (
            DriveKind::ODrive,
            ODriveConfig::new(node()).bring_up_timeout,
        ),
    ] {
        let mut b = Bench::build(d, Moment::Steady);
        match b.hil().rig_mut().drive_mut() {
            VirtualDrive::SensoWheel(w) => w.set_silent(true),
            VirtualDrive::ODrive(o) => o.set_silent(true),
        }
        let t0 = b.clock.now();
        let res = b.s.start(&b.clock);
        let took = b.clock.now() - t0;
        let mut errs = Vec::new();
        let detected = match res {
            Err(e @ DriveError::NoAnswer { .. }) => {
                let text = e.to_string();
                let named = match d {
                    DriveKind::SensoWheel => text.contains("0x210"),
                    DriveKind::ODrive => text.contains(&format!("node {NODE}")),
                };
                if !named {
                    errs.push(format!("error does not name the node: {text}"));
                }
                format!("{} ms: {text}", took.as_millis())
            }
            other => {
                errs.push(format!("expected NoAnswer, got {other:?}"));
                String::new()
            }
        };
        if took != bound {
            errs.push(format!("took {took:?}, stated {bound:?}"));
        }
        if b.s.is_running() || b.s.bus().rig().drive().is_on() {
            errs.push("session running or drive on".into());
        }
        let result = if errs.is_empty() {
            "ok".to_string()
        } else {
            failed.push(format!("bring-up / {d}: {}", errs.join("; ")));
            format!("**FAIL**: {}", errs.join("; "))
        };
        let _ = writeln!(
            md,
            "| drive never answers bring-up | {d} | NoAnswer naming the node; never enabled | = {} ms (bring-up timeout) | {detected} | {result} |",
            bound.as_millis()
        );
    }
    assert!(failed.is_empty(), "{failed:#?}");
    md
}

#[test]
fn fault_injection_matrix() {
    let mut refs = References::default();
    let mut rows = Vec::new();
    for f in catalogue::catalogue() {
        for d in [DriveKind::SensoWheel, DriveKind::ODrive] {
            if !f.applies_to(d) {
                continue;
            }
            let cells = Moment::ALL
                .iter()
                .map(|&m| run::run(&f, d, m, &mut refs))
                .collect();
            rows.push(Row {
                fault: f.name.clone(),
                drive: d,
                expected: f.expected,
                cells,
            });
        }
    }
    let runs: usize = rows.iter().map(|r| r.cells.len()).sum();
    let mut md = format!(
        "{} rows (fault × drive) × {} moments = {runs} runs, each against its bound.\n\n",
        rows.len(),
        Moment::ALL.len()
    );
    md.push_str(&table::matrix(&rows, &mut refs));
    md.push('\n');
    md.push_str(table::NOTES);
    md.push_str("\nBefore the loop runs:\n\n");
    md.push_str(&bring_up_rows());
    let details = table::details(&rows);
    println!("{md}\n{details}");
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"));
    std::fs::write(dir.join("fault_reactions.md"), &md).unwrap();
    std::fs::write(dir.join("fault_reactions_runs.md"), &details).unwrap();
    println!("written to {}", dir.join("fault_reactions.md").display());
    let failed: Vec<_> = rows
        .iter()
        .flat_map(|r| {
            r.cells.iter().filter(|c| !c.ok()).map(move |c| {
                format!(
                    "{} / {} / {}: {}",
                    r.fault,
                    r.drive,
                    c.moment.title(),
                    c.errs.join("; ")
                )
            })
        })
        .collect();
    assert!(
        failed.is_empty(),
        "{} of {runs} runs failed: {failed:#?}",
        failed.len()
    );
}
