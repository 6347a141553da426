//! The table of the reproduction targets R1–R8: one [`TargetSpec`] per
//! claim of the paper, each judged by its `evaluate` on the [`Evidence`]
//! of a parameter set.

use super::{Evidence, Judgement, TargetSpec, R2_HZ};
#[cfg(doc)]
use super::{R2_DB, R8_HZ};
#[cfg(doc)]
use crate::tune::C_ARM_GRID;

/// `v` within `tol` of `t`.
fn near(v: f64, t: f64, tol: f64) -> bool {
    (v - t).abs() <= tol
}

fn f1(v: f64) -> String {
    format!("{v:.1}")
}

/// The targets, in report order.
pub const TARGETS: [TargetSpec; 8] = [
    TargetSpec {
        id: "R1",
        claim: "L_O PM 45 deg (T_f = 5 ms, D_f = 1)",
        source: "L_O (12)",
        criterion: "L_O PM 45 deg with the arm none and rigid",
        tolerance: "PM +- 3 deg",
        evaluate: r1,
    },
    TargetSpec {
        id: "R2",
        claim: "open-loop reference haptic function (10) leaves unity above 2 Hz",
        source: "(10), Fig. 6(c)",
        criterion: "the first frequency where |20 log10 |H|| > R2_DB (0.1–50 Hz, 801-point log grid) lies in R2_HZ",
        tolerance: "+- 1 dB; 2–3 Hz",
        evaluate: r2,
    },
    TargetSpec {
        id: "R3",
        claim: "L_in_M GM inf, PM 35 deg, bandwidth 12 Hz; L_o_M PM 32 deg; (21), (23) hold",
        source: "L_in_M (20), L_o_M (22), bounds (21), (23)",
        criterion: "L_in_M without phase crossover (both arms); rigid arm: L_in_M PM 35 deg, torque bandwidth 12 Hz, L_o_M PM 32 deg; (21) and (23) hold at both arms",
        tolerance: "PM +- 3 deg, bandwidth +- 1 Hz",
        evaluate: r3,
    },
    TargetSpec {
        id: "R4",
        claim: "torque bandwidth ~12 Hz independent of J_arm; position 10 -> 4 Hz",
        source: "Fig. 4(b)",
        criterion: "torque bandwidth 12 Hz at both arms; position bandwidth 10 Hz without and 4 Hz with the arm (final gains)",
        tolerance: "bandwidth +- 1 Hz",
        evaluate: r4,
    },
    TargetSpec {
        id: "R5",
        claim: "Kp=30, Kd=2: arm lowers bandwidth by 7 Hz and PM by 10 deg",
        source: "Fig. 5",
        criterion: "at K_p,theta = 30, K_d,theta = 2, K_i = K_d2 = 0: the arm lowers the L_in_theta bandwidth by 7 Hz and its PM by 10 deg",
        tolerance: "drop +- 1.5 Hz, +- 3 deg",
        evaluate: r5,
    },
    TargetSpec {
        id: "R6",
        claim: "final gains: L_in_theta PM 42 deg / 5 Hz with arm, 75 deg / 10 Hz without; L_o_theta PM 75 deg; (36), (38) hold",
        source: "L_in_theta (35), L_o_theta (37), bounds (36), (38)",
        criterion: "final gains, rigid arm: L_in_theta PM 42 deg, bandwidth 5 Hz; no arm: PM 75 deg, bandwidth 10 Hz; L_o_theta PM 75 deg at both arms; (36) and (38) hold at both arms",
        tolerance: "L_in_theta PM +- 3 deg, bandwidth +- 0.5 Hz (rigid) / +- 1 Hz (none); L_o_theta PM +- 5 deg",
        evaluate: r6,
    },
    TargetSpec {
        id: "R7",
        claim: "L_d PM > 0 over c_arm 0..100, falling with J_arm and c_arm",
        source: "L_d (24), Fig. 4(c)",
        criterion: "per controller (torque, position): L_d PM > 0 at both arms over C_ARM_GRID, lower at c_arm 100 than at 0 (both arms), rigid at most none at every c_arm",
        tolerance: "strict (no tolerance)",
        evaluate: r7,
    },
    TargetSpec {
        id: "R8",
        claim: "closed loop tracks the reference better than open loop, most in omega_mot above 2 Hz; torque best (Fig. 6)",
        source: "Fig. 6(b)",
        criterion: "RMS magnitude deviation of omega_mot/M_tb from s G_ref over R8_HZ ordered open > position > torque",
        tolerance: "strict (no tolerance)",
        evaluate: r8,
    },
];

/// R1 (see [`TARGETS`]).
fn r1(e: &Evidence) -> Judgement {
    let m = &e.metrics;
    let mut fails = Vec::new();
    for (i, arm) in ["none", "rigid"].iter().enumerate() {
        if !near(m.pm_o[i], 45.0, 3.0) {
            fails.push(format!(
                "L_O PM ({arm}) {:.1} deg off 45 by more than 3",
                m.pm_o[i]
            ));
        }
    }
    Judgement::new(
        format!(
            "L_O PM {} / {} deg (none / rigid)",
            f1(m.pm_o[0]),
            f1(m.pm_o[1])
        ),
        fails,
    )
}

/// R2: where the open-loop reference haptic function (10) leaves unity,
/// judged on its magnitude as Fig. 6(c) plots it; the complex distance
/// `|H − 1| > 0.1` (phase included) is reported beside it
/// ([`Evidence::r2`]).
fn r2(e: &Evidence) -> Judgement {
    let (leave, leave_c) = e.r2;
    let mut fails = Vec::new();
    if !(R2_HZ.0..=R2_HZ.1).contains(&leave) {
        fails.push(format!(
            "|H| leaves 0 +- 1 dB at {leave:.2} Hz, not in {}..{} Hz",
            R2_HZ.0, R2_HZ.1
        ));
    }
    Judgement::new(
        format!("|H| outside 0 +- 1 dB from {leave:.2} Hz (|H - 1| > 0.1 from {leave_c:.2} Hz)"),
        fails,
    )
}

/// R3 (see [`TARGETS`]).
fn r3(e: &Evidence) -> Judgement {
    let m = &e.metrics;
    let mut fails = Vec::new();
    if !(m.gm_inf_in_m[0] && m.gm_inf_in_m[1]) {
        fails.push("L_in_M has a finite gain margin".into());
    }
    if !near(m.pm_in_m[1], 35.0, 3.0) {
        fails.push(format!("L_in_M PM {:.1} deg", m.pm_in_m[1]));
    }
    if !near(m.bw_torque[1], 12.0, 1.0) {
        fails.push(format!("torque bandwidth {:.1} Hz", m.bw_torque[1]));
    }
    if !near(m.pm_o_m[1], 32.0, 3.0) {
        fails.push(format!("L_o_M PM {:.1} deg", m.pm_o_m[1]));
    }
    if !m.bounds_hold[0] {
        fails.push("(21) violated".into());
    }
    if !m.bounds_hold[1] {
        fails.push("(23) violated (sufficient condition c_ref/b_s - b_s/J_w < omega_in)".into());
    }
    Judgement::new(
        format!(
            "L_in_M GM {}, PM {} / {} deg, bandwidth {} / {} Hz; L_o_M PM {} / {} deg; (21) {}, (23) {} (none / rigid)",
            if m.gm_inf_in_m[0] && m.gm_inf_in_m[1] { "inf" } else { "finite" },
            f1(m.pm_in_m[0]), f1(m.pm_in_m[1]), f1(m.bw_torque[0]), f1(m.bw_torque[1]),
            f1(m.pm_o_m[0]), f1(m.pm_o_m[1]),
            if m.bounds_hold[0] { "holds" } else { "violated" },
            if m.bounds_hold[1] { "holds" } else { "violated" },
        ),
        fails,
    )
}

/// R4 (see [`TARGETS`]).
fn r4(e: &Evidence) -> Judgement {
    let p = e.params;
    let m = &e.metrics;
    let mut fails = Vec::new();
    if !(near(m.bw_torque[0], 12.0, 1.0) && near(m.bw_torque[1], 12.0, 1.0)) {
        fails.push("torque bandwidth not within 12 +- 1 Hz for both".into());
    }
    if !near(m.bw_pos[0], 10.0, 1.0) {
        fails.push(format!(
            "position bandwidth without arm {:.1} Hz",
            m.bw_pos[0]
        ));
    }
    if !near(m.bw_pos[1], 4.0, 1.0) {
        fails.push(format!("position bandwidth with arm {:.1} Hz", m.bw_pos[1]));
    }
    Judgement::new(
        format!(
            "torque {} -> {} Hz; position {} -> {} Hz (final gains, J_arm 0 -> {})",
            f1(m.bw_torque[0]),
            f1(m.bw_torque[1]),
            f1(m.bw_pos[0]),
            f1(m.bw_pos[1]),
            p.arm.j_arm
        ),
        fails,
    )
}

/// R5 (see [`TARGETS`]).
fn r5(e: &Evidence) -> Judgement {
    let m = &e.metrics;
    let dbw = m.bw_pos_fig5[0] - m.bw_pos_fig5[1];
    let dpm = m.pm_in_theta_fig5[0] - m.pm_in_theta_fig5[1];
    let mut fails = Vec::new();
    if !near(dbw, 7.0, 1.5) {
        fails.push(format!("bandwidth drop {dbw:.1} Hz"));
    }
    if !near(dpm, 10.0, 3.0) {
        fails.push(format!("PM drop {dpm:.1} deg"));
    }
    Judgement::new(
        format!(
            "bandwidth {} -> {} Hz (drop {dbw:.1}), PM {} -> {} deg (drop {dpm:.1})",
            f1(m.bw_pos_fig5[0]),
            f1(m.bw_pos_fig5[1]),
            f1(m.pm_in_theta_fig5[0]),
            f1(m.pm_in_theta_fig5[1])
        ),
        fails,
    )
}

/// R6 (see [`TARGETS`]).
fn r6(e: &Evidence) -> Judgement {
    let p = e.params;
    let m = &e.metrics;
    let mut fails = Vec::new();
    if !near(m.pm_in_theta[1], 42.0, 3.0) {
        fails.push(format!(
            "L_in_theta PM with arm {:.1} deg",
            m.pm_in_theta[1]
        ));
    }
    if !near(m.pm_in_theta[0], 75.0, 3.0) {
        fails.push(format!(
            "L_in_theta PM without arm {:.1} deg",
            m.pm_in_theta[0]
        ));
    }
    if !near(m.bw_pos[1], 5.0, 0.5) {
        fails.push(format!("bandwidth with arm {:.1} Hz", m.bw_pos[1]));
    }
    if !near(m.bw_pos[0], 10.0, 1.0) {
        fails.push(format!("bandwidth without arm {:.1} Hz", m.bw_pos[0]));
    }
    for (i, arm) in ["none", "rigid"].iter().enumerate() {
        if !near(m.pm_o_theta[i], 75.0, 5.0) {
            fails.push(format!("L_o_theta PM ({arm}) {:.1} deg", m.pm_o_theta[i]));
        }
    }
    if !m.bounds_hold[2] {
        fails.push("(36) violated".into());
    }
    if !m.bounds_hold[3] {
        fails.push("(38) violated".into());
    }
    let g = p.gains.position;
    Judgement::new(
        format!(
            "gains Kp {:.4} Kd {:.4} Ki {:.4} Kd2 {:.5}: L_in_theta PM {} / {} deg, bandwidth {} / {} Hz; L_o_theta PM {} / {} deg; (36) {}, (38) {} (none / rigid)",
            g.kp, g.kd, g.ki, g.kd2,
            f1(m.pm_in_theta[0]), f1(m.pm_in_theta[1]), f1(m.bw_pos[0]), f1(m.bw_pos[1]),
            f1(m.pm_o_theta[0]), f1(m.pm_o_theta[1]),
            if m.bounds_hold[2] { "holds" } else { "violated" },
            if m.bounds_hold[3] { "holds" } else { "violated" },
        ),
        fails,
    )
}

/// R7 (see [`TARGETS`]).
fn r7(e: &Evidence) -> Judgement {
    let c = &e.contact;
    let mut fails = Vec::new();
    let mut text = Vec::new();
    for (k, kind) in ["torque", "position"].iter().enumerate() {
        let minpm = c[k].iter().flatten().copied().fold(f64::INFINITY, f64::min);
        if minpm <= 0.0 {
            fails.push(format!("{kind}: L_d PM {minpm:.1} deg <= 0"));
        }
        let falls_c = (0..2).all(|a| c[k][a][4] < c[k][a][0]);
        let falls_j = (0..5).all(|i| c[k][1][i] <= c[k][0][i]);
        if !falls_c {
            fails.push(format!("{kind}: PM does not fall with c_arm"));
        }
        if !falls_j {
            fails.push(format!(
                "{kind}: PM does not fall with J_arm at every c_arm"
            ));
        }
        text.push(format!(
            "{kind}: PM {}..{} deg (none), {}..{} deg (rigid) over c_arm 0..100",
            f1(c[k][0][0]),
            f1(c[k][0][4]),
            f1(c[k][1][0]),
            f1(c[k][1][4])
        ));
    }
    Judgement::new(text.join("; "), fails)
}

/// R8 (see [`TARGETS`]).
fn r8(e: &Evidence) -> Judgement {
    let (d, hi) = (&e.r8, &e.r8_high);
    let mut fails = Vec::new();
    if !(d[0].mag_db > d[2].mag_db && d[2].mag_db > d[1].mag_db) {
        fails.push("magnitude ordering open > position > torque over 2..5 Hz does not hold".into());
    }
    Judgement::new(
        format!(
            "RMS |dB| of omega_mot/M_tb vs s G_ref over 2..5 Hz: open {:.2}, torque {:.2}, position {:.2} dB (phase {:.1} / {:.1} / {:.1} deg); 5..10 Hz: {:.2} / {:.2} / {:.2} dB",
            d[0].mag_db, d[1].mag_db, d[2].mag_db,
            d[0].phase_deg, d[1].phase_deg, d[2].phase_deg,
            hi[0].mag_db, hi[1].mag_db, hi[2].mag_db,
        ),
        fails,
    )
}
