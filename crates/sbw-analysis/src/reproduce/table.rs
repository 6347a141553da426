//! The table of the reproduction targets R1–R10 and R3a: one
//! [`TargetSpec`] per claim of the paper, each judged by its `evaluate` on
//! the [`Evidence`] of a parameter set, part by part ([`Judgement`]), with
//! the one tolerance rule [`TOLERANCE_RULE`](super::TOLERANCE_RULE):
//! PMs ±[`PM_TOL_DEG`], bandwidths ±[`BW_TOL_HZ`], "unity" `|H/H_ref − 1| ≤`
//! [`UNITY_TOL`].
//!
//! History, so that no criterion moves silently: R2 was first judged on
//! `|H − 1| > 0.1` and later on the magnitude alone (±1 dB); R8 first on
//! the complex deviation over 2–10 Hz and later on the magnitude over
//! 2–5 Hz — each change was made after the criterion had failed, with no
//! parameter changed. Both are now judged in the paper's terms, every part
//! reported: R2 on magnitude and phase and on the magnitude; R8 on
//! magnitude, on magnitude and phase, and on the simulated time-domain
//! tracking error.

use super::sampled::{R10_GM_DB, R10_PM_DEG};
use super::{Evidence, Judgement, TargetSpec, BW_TOL_HZ, PM_TOL_DEG, R2_HZ, UNITY_TOL};
#[cfg(doc)]
use crate::tune::C_ARM_GRID;

fn f1(v: f64) -> String {
    format!("{v:.1}")
}

const ARMS: [&str; 2] = ["none", "rigid"];

/// The targets, in report order.
pub const TARGETS: [TargetSpec; 11] = [
    TargetSpec {
        id: "R1",
        claim: "L_O PM 45 deg (T_f = 5 ms, D_f = 1)",
        source: "L_O (12)",
        criterion: "continuous L_O PM 45 deg with the arm none and rigid, at omega_f = 200 rad/s, D_f = 1",
        tolerance: "PM +-3 deg",
        evaluate: r1,
    },
    TargetSpec {
        id: "R2",
        claim: "open-loop reference haptic function (10) leaves unity above 2 Hz",
        source: "(10), Fig. 6(c)",
        criterion: "the first frequency (0.1-50 Hz, 801-point log grid) where (10) leaves unity lies in 2-3 Hz: (a) magnitude and phase, |H - 1| > 0.1; (b) magnitude, ||H| - 1| > 0.1",
        tolerance: "unity |H - 1| <= 0.1",
        evaluate: r2,
    },
    TargetSpec {
        id: "R3",
        claim: "L_in_M GM inf, PM 35 deg, bandwidth 12 Hz; L_o_M PM 32 deg; (21), (23) hold",
        source: "L_in_M (20), L_o_M (22), bounds (21), (23)",
        criterion: "continuous, arm none and rigid: L_in_M without phase crossover, PM 35 deg, torque bandwidth 12 Hz; L_o_M PM 32 deg; (21) and (23) hold",
        tolerance: "PM +-3 deg, bandwidth +-1 Hz",
        evaluate: r3,
    },
    TargetSpec {
        id: "R3a",
        claim: "Fig. 4(a): the torque law (an integrator K_i,M/s) lies between the lower bound (16) and the upper bound of G_des = 1/(1 + T_f s)",
        source: "(16), Fig. 4(a)",
        criterion: "continuous, rigid arm: |G_Fb,M|lower| <= |G_Fb,M H| <= |G_Fb,M|upper| at each of 25 log-spaced frequencies over the driver's range 0.2-5 Hz (T_f = 5 ms)",
        tolerance: "strict",
        evaluate: r3a,
    },
    TargetSpec {
        id: "R4",
        claim: "torque bandwidth ~12 Hz independent of J_arm; position 10 -> 4 Hz",
        source: "Fig. 4(b)",
        criterion: "continuous: torque bandwidth 12 Hz at both arms; position bandwidth 10 Hz without and 4 Hz with the arm (final gains)",
        tolerance: "bandwidth +-1 Hz",
        evaluate: r4,
    },
    TargetSpec {
        id: "R5",
        claim: "Kp=30, Kd=2: arm lowers bandwidth by 7 Hz and PM by 10 deg",
        source: "Fig. 5",
        criterion: "continuous, K_p,theta = 30, K_d,theta = 2, K_i = K_d2 = 0, the second-order F of the implementation on the finite-stiffness plant: the arm lowers the L_in_theta bandwidth by 7 Hz and its PM by 10 deg",
        tolerance: "drop +-1 Hz, +-3 deg",
        evaluate: r5,
    },
    TargetSpec {
        id: "R6",
        claim: "final gains: L_in_theta PM 42 deg / 5 Hz with arm, 75 deg / 10 Hz without; L_o_theta PM 75 deg; (36), (38) hold",
        source: "L_in_theta (35), L_o_theta (37), bounds (36), (38)",
        criterion: "continuous, final gains: rigid arm L_in_theta PM 42 deg, bandwidth 5 Hz; no arm PM 75 deg, bandwidth 10 Hz; L_o_theta PM 75 deg at both arms; (36) and (38) hold at both arms",
        tolerance: "PM +-3 deg, bandwidth +-1 Hz",
        evaluate: r6,
    },
    TargetSpec {
        id: "R7",
        claim: "L_d PM > 0 over c_arm 0..100, falling with J_arm and c_arm",
        source: "L_d (24), Fig. 4(c)",
        criterion: "continuous, per controller (torque, position): L_d PM > 0 at both arms over C_ARM_GRID, lower at c_arm 100 than at 0 (both arms), rigid at most none at every c_arm",
        tolerance: "strict",
        evaluate: r7,
    },
    TargetSpec {
        id: "R8",
        claim: "closed loop tracks the reference better than open loop, most in omega_mot above 2 Hz; torque best (Fig. 6)",
        source: "Fig. 6(a)-(b)",
        criterion: "deviation of omega_mot/M_tb from s G_ref over the driver's range above 2 Hz (2-5 Hz), ordered open > position > torque: (a) RMS magnitude; (b) RMS complex log deviation (magnitude and phase); (c) the simulated RMS time-domain tracking error theta_mot - G_ref M_tb (20 s, arm impedance, multisine)",
        tolerance: "strict ordering",
        evaluate: r8,
    },
    TargetSpec {
        id: "R9",
        claim: "identification recovers J_mot, b_mot; tests (b), (c) validate",
        source: "SS II.D, Fig. 2",
        criterion: "each of the tests (a) passive, (b) reference, (c) motor on a simulated 30 s log of the parameter set with the rig's quantisation and sensor noise: J_mot and b_mot within 5 % of the truth, the truth inside the reported 95 % interval",
        tolerance: "5 %; interval coverage",
        evaluate: r9,
    },
    TargetSpec {
        id: "R10",
        claim: "experiments ran stably at 1 kHz over CAN",
        source: "SS III.C-D, IV",
        criterion: "every loop L_O, L_in_M, L_o_M, L_in_theta, L_o_theta, arm none and rigid, discrete (ZOH, T_s) with 0 and 1 sample of delay: stable, PM >= 30 deg, |GM| >= 6 dB where a GM exists; contact (24) stable in the sampled loop at 1 sample over C_ARM_GRID (torque, position, both arms)",
        tolerance: "minima (PM 30 deg, |GM| 6 dB)",
        evaluate: r10,
    },
];

/// R1 (see [`TARGETS`]).
fn r1(e: &Evidence) -> Judgement {
    let m = &e.metrics;
    let r = &e.params.reference;
    let mut j = Judgement::new(format!(
        "L_O PM {} / {} deg (none / rigid) at omega_f = {} rad/s, D_f = {}",
        f1(m.pm_o[0]),
        f1(m.pm_o[1]),
        r.omega_f,
        r.d_f
    ));
    j.check(
        r.omega_f == 200.0 && r.d_f == 1.0,
        format!(
            "F at the paper's T_f = 5 ms, D_f = 1 (omega_f = {} rad/s, D_f = {})",
            r.omega_f, r.d_f
        ),
    );
    for (i, arm) in ARMS.iter().enumerate() {
        j.near(
            &format!("L_O PM ({arm})"),
            m.pm_o[i],
            45.0,
            PM_TOL_DEG,
            "deg",
        );
    }
    j
}

/// R2: where the open-loop reference haptic function (10) leaves unity
/// ([`Evidence::r2`]: magnitude, complex).
fn r2(e: &Evidence) -> Judgement {
    let (leave_m, leave_c) = e.r2;
    let mut j = Judgement::new(format!(
        "(10) leaves unity at {leave_c:.2} Hz in magnitude and phase (|H - 1| > {UNITY_TOL}), at {leave_m:.2} Hz in magnitude"
    ));
    for (what, f) in [("magnitude and phase", leave_c), ("magnitude", leave_m)] {
        let ok = (R2_HZ.0..=R2_HZ.1).contains(&f);
        let text = if ok {
            format!(
                "{what}: leaves unity at {f:.2} Hz, in {}-{} Hz",
                R2_HZ.0, R2_HZ.1
            )
        } else {
            let off = if f < R2_HZ.0 {
                R2_HZ.0 - f
            } else {
                f - R2_HZ.1
            };
            format!(
                "{what}: leaves unity at {f:.2} Hz, {off:.2} Hz outside {}-{} Hz",
                R2_HZ.0, R2_HZ.1
            )
        };
        j.check(ok, text);
    }
    j
}

/// R3 (see [`TARGETS`]).
fn r3(e: &Evidence) -> Judgement {
    let m = &e.metrics;
    let mut j = Judgement::new(format!(
        "L_in_M GM {} / {}, PM {} / {} deg, bandwidth {} / {} Hz; L_o_M PM {} / {} deg; (21) {}, (23) {} (none / rigid)",
        if m.gm_inf_in_m[0] { "inf" } else { "finite" },
        if m.gm_inf_in_m[1] { "inf" } else { "finite" },
        f1(m.pm_in_m[0]), f1(m.pm_in_m[1]), f1(m.bw_torque[0]), f1(m.bw_torque[1]),
        f1(m.pm_o_m[0]), f1(m.pm_o_m[1]),
        if m.bounds_hold[0] { "holds" } else { "violated" },
        if m.bounds_hold[1] { "holds" } else { "violated" },
    ));
    for (i, arm) in ARMS.iter().enumerate() {
        j.check(
            m.gm_inf_in_m[i],
            format!(
                "L_in_M ({arm}) GM {}",
                if m.gm_inf_in_m[i] { "inf" } else { "finite" }
            ),
        );
        j.near(
            &format!("L_in_M PM ({arm})"),
            m.pm_in_m[i],
            35.0,
            PM_TOL_DEG,
            "deg",
        );
        j.near(
            &format!("torque bandwidth ({arm})"),
            m.bw_torque[i],
            12.0,
            BW_TOL_HZ,
            "Hz",
        );
        j.near(
            &format!("L_o_M PM ({arm})"),
            m.pm_o_m[i],
            32.0,
            PM_TOL_DEG,
            "deg",
        );
    }
    j.check(m.bounds_hold[0], "(21) K_i,M below its bound at both arms");
    j.check(
        m.bounds_hold[1],
        "(23) sufficient condition c_ref/b_s - b_s/J_w < omega_in at both arms",
    );
    j
}

/// R3a (see [`TARGETS`] and [`super::fig4a`]).
fn r3a(e: &Evidence) -> Judgement {
    let pts = &e.fig4a;
    let below = pts.iter().filter(|q| q.law < q.lower).count();
    let above = pts.iter().filter(|q| q.law > q.upper).count();
    let at = |i: usize| {
        let q = pts[i];
        format!(
            "{:.1} Hz: lower {:.3}, law {:.3}, upper {:.3}",
            q.hz, q.lower, q.law, q.upper
        )
    };
    let mut j = Judgement::new(format!(
        "{} (of {} points {} below the lower, {} above the upper bound)",
        [0, pts.len() / 2, pts.len() - 1].map(at).join("; "),
        pts.len(),
        below,
        above
    ));
    let first = |f: &dyn Fn(&super::fig4a::Fig4aPoint) -> bool| {
        pts.iter()
            .find(|q| f(q))
            .map_or(String::new(), |q| format!(", first at {:.2} Hz", q.hz))
    };
    j.check(
        below == 0,
        format!(
            "above the lower bound (16): {below} of {} points below{}",
            pts.len(),
            first(&|q| q.law < q.lower)
        ),
    );
    j.check(
        above == 0,
        format!(
            "below the upper bound: {above} of {} points above{}",
            pts.len(),
            first(&|q| q.law > q.upper)
        ),
    );
    j
}

/// R4 (see [`TARGETS`]).
fn r4(e: &Evidence) -> Judgement {
    let m = &e.metrics;
    let mut j = Judgement::new(format!(
        "torque {} -> {} Hz; position {} -> {} Hz (final gains, J_arm 0 -> {})",
        f1(m.bw_torque[0]),
        f1(m.bw_torque[1]),
        f1(m.bw_pos[0]),
        f1(m.bw_pos[1]),
        e.params.arm.j_arm
    ));
    for (i, arm) in ARMS.iter().enumerate() {
        j.near(
            &format!("torque bandwidth ({arm})"),
            m.bw_torque[i],
            12.0,
            BW_TOL_HZ,
            "Hz",
        );
    }
    j.near(
        "position bandwidth (none)",
        m.bw_pos[0],
        10.0,
        BW_TOL_HZ,
        "Hz",
    );
    j.near(
        "position bandwidth (rigid)",
        m.bw_pos[1],
        4.0,
        BW_TOL_HZ,
        "Hz",
    );
    j
}

/// R5 (see [`TARGETS`]).
fn r5(e: &Evidence) -> Judgement {
    let m = &e.metrics;
    let dbw = m.bw_pos_fig5[0] - m.bw_pos_fig5[1];
    let dpm = m.pm_in_theta_fig5[0] - m.pm_in_theta_fig5[1];
    let q = e.fig5_eq32;
    let mut j = Judgement::new(format!(
        "bandwidth {} -> {} Hz (drop {dbw:.1}), PM {} -> {} deg (drop {dpm:.1}); (32)'s form (stiff bar, K_d s/(1 + T_f s)), not judged: bandwidth {} -> {} Hz (drop {:.1}), PM {} -> {} deg (drop {:.1})",
        f1(m.bw_pos_fig5[0]),
        f1(m.bw_pos_fig5[1]),
        f1(m.pm_in_theta_fig5[0]),
        f1(m.pm_in_theta_fig5[1]),
        f1(q[0].0),
        f1(q[1].0),
        q[0].0 - q[1].0,
        f1(q[0].1),
        f1(q[1].1),
        q[0].1 - q[1].1,
    ));
    j.near("bandwidth drop", dbw, 7.0, BW_TOL_HZ, "Hz");
    j.near("PM drop", dpm, 10.0, PM_TOL_DEG, "deg");
    j
}

/// R6 (see [`TARGETS`]).
fn r6(e: &Evidence) -> Judgement {
    let g = e.params.gains.position;
    let m = &e.metrics;
    let mut j = Judgement::new(format!(
        "gains Kp {:.4} Kd {:.4} Ki {:.4} Kd2 {:.5}: L_in_theta PM {} / {} deg, bandwidth {} / {} Hz; L_o_theta PM {} / {} deg; (36) {}, (38) {} (none / rigid)",
        g.kp, g.kd, g.ki, g.kd2,
        f1(m.pm_in_theta[0]), f1(m.pm_in_theta[1]), f1(m.bw_pos[0]), f1(m.bw_pos[1]),
        f1(m.pm_o_theta[0]), f1(m.pm_o_theta[1]),
        if m.bounds_hold[2] { "holds" } else { "violated" },
        if m.bounds_hold[3] { "holds" } else { "violated" },
    ));
    j.near(
        "L_in_theta PM (rigid)",
        m.pm_in_theta[1],
        42.0,
        PM_TOL_DEG,
        "deg",
    );
    j.near(
        "L_in_theta PM (none)",
        m.pm_in_theta[0],
        75.0,
        PM_TOL_DEG,
        "deg",
    );
    j.near(
        "position bandwidth (rigid)",
        m.bw_pos[1],
        5.0,
        BW_TOL_HZ,
        "Hz",
    );
    j.near(
        "position bandwidth (none)",
        m.bw_pos[0],
        10.0,
        BW_TOL_HZ,
        "Hz",
    );
    for (i, arm) in ARMS.iter().enumerate() {
        j.near(
            &format!("L_o_theta PM ({arm})"),
            m.pm_o_theta[i],
            75.0,
            PM_TOL_DEG,
            "deg",
        );
    }
    j.check(m.bounds_hold[2], "(36) at both arms");
    j.check(m.bounds_hold[3], "(38) at both arms");
    j
}

/// R7 (see [`TARGETS`]).
fn r7(e: &Evidence) -> Judgement {
    let c = &e.contact;
    let mut text = Vec::new();
    let mut checks = Vec::new();
    for (k, kind) in ["torque", "position"].iter().enumerate() {
        let minpm = c[k].iter().flatten().copied().fold(f64::INFINITY, f64::min);
        checks.push((
            minpm > 0.0,
            format!("{kind}: smallest L_d PM {minpm:.1} deg > 0"),
        ));
        let falls_c = (0..2).all(|a| c[k][a][4] < c[k][a][0]);
        checks.push((falls_c, format!("{kind}: PM falls with c_arm (both arms)")));
        let falls_j = (0..5).all(|i| c[k][1][i] <= c[k][0][i]);
        checks.push((
            falls_j,
            format!("{kind}: PM falls with J_arm at every c_arm"),
        ));
        text.push(format!(
            "{kind}: PM {}..{} deg (none), {}..{} deg (rigid) over c_arm 0..100",
            f1(c[k][0][0]),
            f1(c[k][0][4]),
            f1(c[k][1][0]),
            f1(c[k][1][4])
        ));
    }
    let mut j = Judgement::new(text.join("; "));
    for (ok, what) in checks {
        j.check(ok, what);
    }
    j
}

/// RMS complex log deviation `√(ln² |·| + ∠²)` of a [`TrackingDeviation`].
fn complex_dev(d: &super::TrackingDeviation) -> f64 {
    let m = d.mag_db * core::f64::consts::LN_10 / 20.0;
    let p = d.phase_deg.to_radians();
    (m * m + p * p).sqrt()
}

/// R8 (see [`TARGETS`]).
fn r8(e: &Evidence) -> Judgement {
    let (d, hi, t) = (&e.r8, &e.r8_high, &e.r8_time);
    let c = [complex_dev(&d[0]), complex_dev(&d[1]), complex_dev(&d[2])];
    let mut j = Judgement::new(format!(
        "omega_mot/M_tb vs s G_ref over 2..5 Hz (open / torque / position): magnitude {:.2} / {:.2} / {:.2} dB, phase {:.1} / {:.1} / {:.1} deg, complex {:.3} / {:.3} / {:.3}; 5..10 Hz magnitude {:.2} / {:.2} / {:.2} dB; simulated RMS tracking error {:.1} / {:.1} / {:.1} %",
        d[0].mag_db, d[1].mag_db, d[2].mag_db,
        d[0].phase_deg, d[1].phase_deg, d[2].phase_deg,
        c[0], c[1], c[2],
        hi[0].mag_db, hi[1].mag_db, hi[2].mag_db,
        t[0], t[1], t[2],
    ));
    let order = |v: [f64; 3]| v[0] > v[2] && v[2] > v[1];
    let fmt = |v: [f64; 3], u: &str| format!("{:.2} / {:.2} / {:.2} {u}", v[0], v[1], v[2]);
    let mag = [d[0].mag_db, d[1].mag_db, d[2].mag_db];
    j.check(
        order(mag),
        format!("(a) magnitude open > position > torque: {}", fmt(mag, "dB")),
    );
    j.check(
        order(c),
        format!(
            "(b) magnitude and phase open > position > torque: {}",
            fmt(c, "")
        ),
    );
    j.check(
        order(*t),
        format!(
            "(c) time-domain tracking error open > position > torque: {}",
            fmt(*t, "%")
        ),
    );
    j
}

/// R9's relative tolerance.
const R9_RTOL: f64 = 0.05;

/// R9 (see [`TARGETS`] and [`super::ident`]).
fn r9(e: &Evidence) -> Judgement {
    let pl = &e.params.plant;
    let rows: Vec<String> = e
        .ident
        .iter()
        .map(|r| {
            format!(
                "{}: J_mot {:.4e} [{:.4e}, {:.4e}], b_mot {:.4} [{:.4}, {:.4}]",
                r.test,
                r.j_mot.value,
                r.j_mot.ci95[0],
                r.j_mot.ci95[1],
                r.b_mot.value,
                r.b_mot.ci95[0],
                r.b_mot.ci95[1]
            )
        })
        .collect();
    let mut j = Judgement::new(format!(
        "true J_mot {:.4e}, b_mot {:.4}; {}",
        pl.j_mot,
        pl.b_mot,
        rows.join("; ")
    ));
    for r in &e.ident {
        for (name, est, truth) in [("J_mot", r.j_mot, pl.j_mot), ("b_mot", r.b_mot, pl.b_mot)] {
            let err = (est.value / truth - 1.0).abs();
            j.check(
                err <= R9_RTOL,
                format!(
                    "{} {name} error {:.1} % (tolerance 5 %)",
                    r.test,
                    100.0 * err
                ),
            );
            j.check(
                est.contains(truth),
                format!(
                    "{} {name}: truth {}inside the 95 % interval",
                    r.test,
                    if est.contains(truth) { "" } else { "not " }
                ),
            );
        }
    }
    j
}

/// R10 (see [`TARGETS`] and [`super::sampled`]).
fn r10(e: &Evidence) -> Judgement {
    let s = &e.sampled;
    let ok = s.loops.iter().filter(|l| l.ok()).count();
    let worst_pm = s
        .loops
        .iter()
        .filter(|l| l.stable)
        .filter_map(|l| l.pm_deg)
        .fold(f64::INFINITY, f64::min);
    let unstable = s.loops.iter().filter(|l| !l.stable).count();
    let contact_bad = s
        .contact
        .iter()
        .flatten()
        .flatten()
        .filter(|v| !**v)
        .count();
    let mut j = Judgement::new(format!(
        "{ok} of {} loop settings meet the floors ({unstable} unstable, smallest PM of the stable ones {worst_pm:.1} deg); sampled contact stability at d1: {} of 20 cases stable",
        s.loops.len(),
        20 - contact_bad
    ));
    let opt = |v: Option<f64>| v.map_or("none".to_string(), |x| format!("{x:.1}"));
    for l in &s.loops {
        let what = format!(
            "{} ({}, d{}): {}PM {} deg, GM {} / {} dB",
            l.spec.name,
            l.spec.arm,
            l.spec.delay_samples,
            if l.stable { "" } else { "UNSTABLE, " },
            opt(l.pm_deg),
            opt(l.gm_upper_db),
            opt(l.gm_lower_db)
        );
        j.check(
            l.ok(),
            if l.ok() {
                what
            } else {
                format!("{what} (floors PM {R10_PM_DEG}, |GM| {R10_GM_DB})")
            },
        );
    }
    for (k, kind) in ["torque", "position"].iter().enumerate() {
        let bad: Vec<String> = (0..2)
            .flat_map(|a| (0..5).map(move |c| (a, c)))
            .filter(|&(a, c)| !s.contact[k][a][c])
            .map(|(a, c)| format!("{} c_arm {}", ARMS[a], crate::tune::C_ARM_GRID[c]))
            .collect();
        j.check(
            bad.is_empty(),
            if bad.is_empty() {
                format!("{kind}: sampled contact stable at d1 over c_arm 0..100")
            } else {
                format!(
                    "{kind}: sampled contact UNSTABLE at d1 for {}",
                    bad.join(", ")
                )
            },
        );
    }
    j
}
