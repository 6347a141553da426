//! The calibration search: the plant, reference and gains fitted to the
//! paper's reproduction targets R1–R8 ([`crate::reproduce`]) inside the
//! SPEC §7 physical ranges (the paper publishes no parameters).
//!
//! [`objective`] is the weighted sum of squared normalised residuals
//! `Σ ((value − target)/scale)²` over the targets of [`TERMS`] (the values
//! from [`metrics`]: continuous design, plus the stability of every loop in
//! the discrete implementation), plus hinge penalties for the inequality
//! targets (bounds (21), (23), (36), (38)), the R8 tracking ordering
//! ([`tracking_rms`]: hinge penalties on `torque ≤ 0.7·open`,
//! `position ≤ 0.9·open`, `torque ≤ position`) and `100` for every
//! discrete loop (0 delay) that is unstable. [`calibrate`] minimises it
//! with a deterministic coordinate (pattern) search over the vector of
//! [`DIMS`], each mapped (log-scale) onto its SPEC §7 physical range, so
//! every iterate is physical. The ignored test `run_calibration` runs the
//! search from [`Params::start`] and from [`R1R7_X`] (the point fitted to
//! R1–R7 only, which is `Params::chugh2018`) and prints the better point.
//!
//! R8 enters the objective through the magnitude of `ω_mot/M_tb` over the
//! driver's excitation range 2–5 Hz ([`tracking_rms`], [`R8_HZ`]), the
//! criterion R8 is judged by; at [`R1R7_X`] its penalty is 0.

use crate::reproduce::sampled::Sampled;
use crate::reproduce::{metrics, tracking_deviation, Metrics, R8_HZ};
use crate::AnalysisError;
use sbw_core::params::{FeedbackFilter, Params, ReferenceParams};

/// One calibrated dimension: name, lower and upper bound (log-mapped).
#[derive(Clone, Copy, Debug)]
pub struct Dim {
    /// Name (the TOML key or the reference mode parameter).
    pub name: &'static str,
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
}

/// The calibrated vector. Plant and arm bounds are SPEC §7's physical
/// ranges (`j_arm` ≥ 0.01 so that "with arm" means something); the
/// reference is built by [`ReferenceParams::from_modes`] with
/// `J_ref = jref_ratio · J_mot` (≥ 5 J_mot), yaw 1–2 Hz, pinion 2–3 Hz
/// (damping ratios and `ζ_z` as in `start`); `ω_f = 200`, `D_f = 1` fixed.
pub const DIMS: [Dim; 17] = [
    Dim {
        name: "j_s",
        lo: 0.02,
        hi: 0.06,
    },
    Dim {
        name: "b_s",
        lo: 0.005,
        hi: 0.5,
    },
    Dim {
        name: "c_tb",
        lo: 50.0,
        hi: 2000.0,
    },
    Dim {
        name: "k_tb",
        lo: 0.01,
        hi: 1.0,
    },
    Dim {
        name: "j_mot",
        lo: 0.002,
        hi: 0.03,
    },
    Dim {
        name: "b_mot",
        lo: 0.01,
        hi: 0.5,
    },
    Dim {
        name: "j_arm",
        lo: 0.01,
        hi: 0.15,
    },
    Dim {
        name: "jref_ratio",
        lo: 5.0,
        hi: 40.0,
    },
    Dim {
        name: "c_ref",
        lo: 2.0,
        hi: 40.0,
    },
    Dim {
        name: "yaw_hz",
        lo: 1.0,
        hi: 2.0,
    },
    Dim {
        name: "pinion_hz",
        lo: 2.0,
        hi: 3.0,
    },
    Dim {
        name: "torque.kp",
        lo: 0.05,
        hi: 20.0,
    },
    Dim {
        name: "torque.ki",
        lo: 1.0,
        hi: 3000.0,
    },
    Dim {
        name: "position.kp",
        lo: 1.0,
        hi: 500.0,
    },
    Dim {
        name: "position.kd",
        lo: 0.01,
        hi: 20.0,
    },
    Dim {
        name: "position.ki",
        lo: 0.1,
        hi: 3000.0,
    },
    Dim {
        name: "position.kd2",
        lo: 1e-5,
        hi: 0.1,
    },
];

/// The second starting point of the search: the point fitted to R1–R7
/// only (the objective without [`r8_penalty`]), in the order of [`DIMS`].
pub const R1R7_X: [f64; 17] = [
    3.501738e-2,
    5.000000e-1,
    9.008016e2,
    5.000000e-1,
    4.769580e-3,
    1.837691e-1,
    9.768152e-2,
    1.066417e1,
    2.304151e1,
    1.0,
    3.0,
    9.267573e-1,
    1.126107e2,
    4.964613e1,
    2.029913e0,
    2.520942e2,
    1.333521e-2,
];

/// The reference mode parameters kept fixed: yaw ζ, pinion ζ, ζ_z.
const ZETAS: (f64, f64, f64) = (0.5, 0.35, 0.6);

/// Build parameters from a physical vector (in the order of [`DIMS`]);
/// `c_arm`, `k_arm`, `T_s` from `base`.
#[must_use]
pub fn params_from(x: &[f64; 17], base: &Params) -> Params {
    let mut p = *base;
    p.plant.j_s = x[0];
    p.plant.b_s = x[1];
    p.plant.c_tb = x[2];
    p.plant.k_tb = x[3];
    p.plant.j_mot = x[4];
    p.plant.b_mot = x[5];
    p.arm.j_arm = x[6];
    p.reference = ReferenceParams::from_modes(
        x[7] * x[4],
        x[8],
        x[9],
        ZETAS.0,
        x[10],
        ZETAS.1,
        ZETAS.2,
        200.0,
        1.0,
    );
    p.gains.torque.kp = x[11];
    p.gains.torque.ki = x[12];
    p.gains.position.kp = x[13];
    p.gains.position.kd = x[14];
    p.gains.position.ki = x[15];
    p.gains.position.kd2 = x[16];
    p
}

fn to_unit<const N: usize>(dims: &[Dim; N], x: &[f64; N]) -> [f64; N] {
    let mut u = [0.0; N];
    for i in 0..N {
        let d = dims[i];
        let v = x[i].clamp(d.lo, d.hi);
        u[i] = (v / d.lo).ln() / (d.hi / d.lo).ln();
    }
    u
}

fn from_unit<const N: usize>(dims: &[Dim; N], u: &[f64; N]) -> [f64; N] {
    let mut x = [0.0; N];
    for i in 0..N {
        let d = dims[i];
        x[i] = d.lo * (d.hi / d.lo).powf(u[i].clamp(0.0, 1.0));
    }
    x
}

/// The vector of [`DIMS`] read back from parameters (reference modes from
/// `start` when `p`'s reference was not built by `from_modes`: the yaw and
/// pinion frequencies are recovered from the denominator's roots only
/// approximately, so pass them).
#[must_use]
pub fn vector_of(p: &Params, yaw_hz: f64, pinion_hz: f64) -> [f64; 17] {
    [
        p.plant.j_s,
        p.plant.b_s,
        p.plant.c_tb,
        p.plant.k_tb,
        p.plant.j_mot,
        p.plant.b_mot,
        p.arm.j_arm,
        p.reference.j_ref() / p.plant.j_mot,
        p.reference.c_ref(),
        yaw_hz,
        pinion_hz,
        p.gains.torque.kp,
        p.gains.torque.ki,
        p.gains.position.kp,
        p.gains.position.kd,
        p.gains.position.ki.max(DIMS[15].lo),
        p.gains.position.kd2.max(DIMS[16].lo),
    ]
}

/// R8 hinge ratios: `torque ≤ R8_TORQUE·open`, `position ≤
/// R8_POSITION·open`, `torque ≤ position`.
pub const R8_TORQUE: f64 = 0.7;
/// See [`R8_TORQUE`].
pub const R8_POSITION: f64 = 0.9;

/// R8 (Fig. 6(b)): the RMS magnitude deviation \[dB\] of `ω_mot/M_tb` from
/// `s G_ref` over [`R8_HZ`] for `[open, torque, position]`. R8 is judged
/// on the magnitude, as Fig. 6 plots it and as the paper's tracking
/// argument (10), (14) is about the motor impedance's gain; the phase is
/// reported beside it by [`targets`](crate::reproduce::targets) (closed loops lag more: the torque
/// loop inherits `F`'s lag and acts like a first-order lag at `K_i,M`).
pub fn tracking_rms(p: &Params) -> Result<[f64; 3], AnalysisError> {
    let d = tracking_deviation(p, R8_HZ)?;
    Ok([d[0].mag_db, d[1].mag_db, d[2].mag_db])
}

/// The R8 hinge violation of [`tracking_rms`] (0 when the ordering holds
/// with the margins [`R8_TORQUE`], [`R8_POSITION`]).
#[must_use]
pub fn r8_violation(t: [f64; 3]) -> f64 {
    let [o, tq, ps] = t;
    if !(o.is_finite() && tq.is_finite() && ps.is_finite()) {
        return 1.0;
    }
    (tq / (R8_TORQUE * o) - 1.0).max(0.0)
        + (ps / (R8_POSITION * o) - 1.0).max(0.0)
        + (tq / ps - 1.0).max(0.0)
}

/// Weighted squared normalised residuals: (target, scale) per term, in the
/// order of [`residuals`].
pub const TERMS: [(&str, f64, f64); 15] = [
    ("R1 L_O PM (arm farther from 45) [deg]", 45.0, 3.0),
    ("R3 L_in_M PM rigid [deg]", 35.0, 3.0),
    ("R3 torque bandwidth rigid [Hz]", 12.0, 1.0),
    ("R3 L_o_M PM rigid [deg]", 32.0, 3.0),
    ("R4 torque bandwidth none [Hz]", 12.0, 1.0),
    ("R4 position bandwidth none [Hz]", 10.0, 1.0),
    ("R4 position bandwidth rigid [Hz]", 4.0, 1.0),
    ("R5 position bandwidth drop at Kp30 Kd2 [Hz]", 7.0, 1.0),
    ("R5 L_in_theta PM drop at Kp30 Kd2 [deg]", 10.0, 2.0),
    ("R6 L_in_theta PM rigid [deg]", 42.0, 3.0),
    ("R6 L_in_theta PM none [deg]", 75.0, 3.0),
    ("R6 position bandwidth rigid [Hz]", 5.0, 0.5),
    ("R6 position bandwidth none [Hz]", 10.0, 1.0),
    ("R6 L_o_theta PM (arm farther from 75) [deg]", 75.0, 5.0),
    ("R3 L_in_M PM none [deg]", 35.0, 6.0),
];

fn farther(v: [f64; 2], t: f64) -> f64 {
    if (v[0] - t).abs() >= (v[1] - t).abs() {
        v[0]
    } else {
        v[1]
    }
}

/// The reproduced values of [`TERMS`].
#[must_use]
pub fn residuals(m: &Metrics) -> [f64; 15] {
    [
        farther(m.pm_o, 45.0),
        m.pm_in_m[1],
        m.bw_torque[1],
        m.pm_o_m[1],
        m.bw_torque[0],
        m.bw_pos[0],
        m.bw_pos[1],
        m.bw_pos_fig5[0] - m.bw_pos_fig5[1],
        m.pm_in_theta_fig5[0] - m.pm_in_theta_fig5[1],
        m.pm_in_theta[1],
        m.pm_in_theta[0],
        m.bw_pos[1],
        m.bw_pos[0],
        farther(m.pm_o_theta, 75.0),
        m.pm_in_m[0],
    ]
}

/// The R1–R7 part of the objective (residuals, bound hinges, GM,
/// continuous and discrete stability); `1e6` where the analysis fails.
#[must_use]
pub fn objective_r1_r7(p: &Params) -> f64 {
    let Ok(m) = metrics(p, false) else {
        return 1e6;
    };
    let mut j = 0.0;
    for ((_, t, s), v) in TERMS.iter().zip(residuals(&m)) {
        let r = if v.is_finite() { (v - t) / s } else { 30.0 };
        j += r * r;
    }
    for (k, v) in m.bounds_violation.iter().enumerate() {
        // (23) gets a lower weight: it is a sufficient condition only.
        let w = if k == 1 { 10.0 } else { 100.0 };
        j += w * (v + if *v > 0.0 { 0.05 } else { 0.0 });
    }
    if !m.gm_inf_in_m[0] || !m.gm_inf_in_m[1] {
        j += 10.0;
    }
    if !m.continuous_stable {
        j += 1000.0;
    }
    j += 100.0 * m.discrete_d0_unstable as f64;
    j
}

/// The R8 penalty of [`objective`]: `100·(v + 0.05)` for a hinge
/// violation `v > 0` of [`r8_violation`], `100` where it fails.
#[must_use]
pub fn r8_penalty(p: &Params) -> f64 {
    match tracking_rms(p) {
        Ok(t) => {
            let v = r8_violation(t);
            100.0 * (v + if v > 0.0 { 0.05 } else { 0.0 })
        }
        Err(_) => 100.0,
    }
}

/// The calibration objective (module docs): [`objective_r1_r7`] plus
/// [`r8_penalty`].
#[must_use]
pub fn objective(p: &Params) -> f64 {
    objective_r1_r7(p) + r8_penalty(p)
}

/// The weight of R10 in [`objective_r10`]: per unit of
/// [`Sampled::shortfall`] (10° of PM, 2 dB of GM, an unstable loop = 10).
pub const R10_WEIGHT: f64 = 100.0;

/// [`objective`] plus R10 (the sampled loop at 0 and 1 sample of delay,
/// [`crate::reproduce::sampled`]): `R10_WEIGHT · shortfall`, `1e6` where the
/// analysis fails.
#[must_use]
pub fn objective_r10(p: &Params) -> f64 {
    match Sampled::gather(p) {
        Ok(s) => objective(p) + R10_WEIGHT * s.shortfall(),
        Err(_) => 1e6,
    }
}

/// The floors the rig search aims at, above R10's 30° / 6 dB so that the
/// preset keeps R10 under the rounding of its printed values and small
/// plant changes: PM \[deg\], |GM| \[dB\].
pub const RIG_FLOORS: (f64, f64) = (33.0, 7.0);

/// [`objective`] plus `R10_WEIGHT ·` the shortfall against [`RIG_FLOORS`]:
/// the objective of the rig search ([`RIG_DIMS`]).
#[must_use]
pub fn objective_rig(p: &Params) -> f64 {
    match Sampled::gather(p) {
        Ok(s) => objective(p) + R10_WEIGHT * s.shortfall_against(RIG_FLOORS.0, RIG_FLOORS.1),
        Err(_) => 1e6,
    }
}

/// The joint search of R1–R8 and R10 (the ignored test `run_joint_calibration`): [`DIMS`]
/// plus the torque-feedback low-pass `H` (its `ω`, `ζ`; beyond the paper).
pub const JOINT_DIMS: [Dim; 19] = {
    let mut d = [Dim {
        name: "",
        lo: 1.0,
        hi: 2.0,
    }; 19];
    let mut i = 0;
    while i < 17 {
        d[i] = DIMS[i];
        i += 1;
    }
    d[17] = Dim {
        name: "torque.filter.omega",
        lo: 60.0,
        hi: 2000.0,
    };
    d[18] = Dim {
        name: "torque.filter.zeta",
        lo: 0.3,
        hi: 1.5,
    };
    d
};

/// Parameters of a [`JOINT_DIMS`] vector.
#[must_use]
pub fn joint_params_from(x: &[f64; 19], base: &Params) -> Params {
    let mut head = [0.0; 17];
    head.copy_from_slice(&x[..17]);
    let mut p = params_from(&head, base);
    p.gains.torque.filter = Some(FeedbackFilter::LowPass {
        omega: x[17],
        zeta: x[18],
    });
    p
}

/// The rig search: the controller's design variables only, on a fixed
/// plant, arm and reference modes (the same rig and the same steering
/// feel): `ω_f`, `D_f` of F (8), the torque gains and low-pass `H`, the
/// four position gains.
pub const RIG_DIMS: [Dim; 10] = [
    Dim {
        name: "reference.omega_f",
        lo: 30.0,
        hi: 400.0,
    },
    Dim {
        name: "reference.d_f",
        lo: 0.5,
        hi: 2.0,
    },
    DIMS[11],
    DIMS[12],
    JOINT_DIMS[17],
    JOINT_DIMS[18],
    DIMS[13],
    DIMS[14],
    DIMS[15],
    DIMS[16],
];

/// Parameters of a [`RIG_DIMS`] vector on `base`'s plant, arm and reference
/// modes.
#[must_use]
pub fn rig_params_from(x: &[f64; 10], base: &Params) -> Params {
    let mut p = *base;
    p.reference.omega_f = x[0];
    p.reference.d_f = x[1];
    p.gains.torque.kp = x[2];
    p.gains.torque.ki = x[3];
    p.gains.torque.filter = Some(FeedbackFilter::LowPass {
        omega: x[4],
        zeta: x[5],
    });
    p.gains.position.kp = x[6];
    p.gains.position.kd = x[7];
    p.gains.position.ki = x[8];
    p.gains.position.kd2 = x[9];
    p
}

/// Result of a search.
#[derive(Clone, Debug, PartialEq)]
pub struct Calibration {
    /// The physical vector (order of [`DIMS`]).
    pub x: [f64; 17],
    /// The parameters.
    pub params: Params,
    /// The objective there.
    pub objective: f64,
    /// Objective evaluations used.
    pub evaluations: usize,
}

/// Deterministic coordinate search from `x0` (module docs) over
/// [`DIMS`] with [`objective`]: each coordinate in turn tries `±step` in
/// the unit (log-mapped) space, the step halves after a sweep without
/// improvement; stops at `min_step` or `max_evals`.
#[must_use]
pub fn calibrate(base: &Params, x0: &[f64; 17], max_evals: usize, min_step: f64) -> Calibration {
    let s = search(
        &DIMS,
        x0,
        &|x| params_from(x, base),
        &objective,
        max_evals,
        min_step,
    );
    Calibration {
        x: s.x,
        params: params_from(&s.x, base),
        objective: s.objective,
        evaluations: s.evaluations,
    }
}

/// Result of [`search`].
#[derive(Clone, Debug, PartialEq)]
pub struct Search<const N: usize> {
    /// The physical vector (order of the dimensions).
    pub x: [f64; N],
    /// The objective there.
    pub objective: f64,
    /// Objective evaluations used.
    pub evaluations: usize,
}

/// The coordinate search of [`calibrate`] over any log-mapped dimensions
/// `dims`: `build` turns a physical vector into parameters, `objective`
/// scores them (lower is better).
pub fn search<const N: usize>(
    dims: &[Dim; N],
    x0: &[f64; N],
    build: &dyn Fn(&[f64; N]) -> Params,
    objective: &dyn Fn(&Params) -> f64,
    max_evals: usize,
    min_step: f64,
) -> Search<N> {
    let mut u = to_unit(dims, x0);
    let mut best = objective(&build(&from_unit(dims, &u)));
    let mut evals = 1;
    let mut step = 0.125;
    while step >= min_step && evals < max_evals {
        let mut improved = false;
        for i in 0..N {
            for dir in [1.0, -1.0] {
                let mut t = u;
                t[i] = (t[i] + dir * step).clamp(0.0, 1.0);
                if t[i] == u[i] {
                    continue;
                }
                let j = objective(&build(&from_unit(dims, &t)));
                evals += 1;
                if j < best {
                    best = j;
                    u = t;
                    improved = true;
                    break;
                }
            }
        }
        if !improved {
            step *= 0.5;
        }
    }
    Search {
        x: from_unit(dims, &u),
        objective: best,
        evaluations: evals,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::loops::{Loop, LoopSpec};
    use crate::margins::loop_margins;
    use crate::reproduce::stable;
    use crate::{Arm, Domain};

    #[test]
    fn unit_map_round_trips() {
        let x = vector_of(&Params::start(), 1.2, 2.5);
        let y = from_unit(&DIMS, &to_unit(&DIMS, &x));
        for i in 0..17 {
            assert!((x[i] - y[i]).abs() < 1e-9 * x[i].abs(), "{i}");
        }
        let p = params_from(&x, &Params::start());
        let s = Params::start();
        for (a, b) in p.reference.den.iter().zip(s.reference.den) {
            assert!((a - b).abs() < 1e-9 * b.abs());
        }
    }

    #[test]
    fn chugh2018_validates_and_every_discrete_d0_loop_is_stable() {
        let p = Params::chugh2018();
        p.validate().unwrap();
        for arm in Arm::ALL {
            for l in Loop::ALL {
                assert!(stable(&p, l, arm, 0).unwrap(), "{l} {arm}");
                let m = loop_margins(&p, &LoopSpec::new(l, arm, Domain::Continuous, 0)).unwrap();
                assert!(m.stable, "{l} {arm} continuous");
            }
        }
        // The preset is the R1–R7 search's point: that objective is small
        // (it misses R8, see `Params::chugh2018`).
        assert!(objective_r1_r7(&p) < 200.0, "{}", objective_r1_r7(&p));
    }

    /// Re-run the calibration (slow; `cargo test -p sbw-analysis --release
    /// run_calibration -- --ignored --nocapture`) and print the numbers
    /// `Params::chugh2018` holds.
    #[test]
    #[ignore = "slow: the calibration search"]
    fn run_calibration() {
        let s = Params::start();
        let x0 = vector_of(&s, 1.2, 2.5);
        let n: usize = std::env::var("CAL_EVALS")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(20_000);
        // Restarts (step back to 0.125) from the previous optimum while
        // they improve, `CAL_RESTARTS` at most (default 4).
        let restarts: usize = std::env::var("CAL_RESTARTS")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(4);
        let mut c = calibrate(&s, &x0, n, 1.0 / 1024.0);
        // Second start: the earlier R1–R7 preset; keep the better.
        let c2 = calibrate(&s, &R1R7_X, n, 1.0 / 1024.0);
        println!(
            "from start: objective {}; from R1R7_X: objective {}",
            c.objective, c2.objective
        );
        let evals = c.evaluations + c2.evaluations;
        if c2.objective < c.objective {
            c = c2;
        }
        c.evaluations = evals;
        for _ in 0..restarts {
            let d = calibrate(&s, &c.x, n, 1.0 / 1024.0);
            let better = d.objective < c.objective - 1e-9;
            let evals = c.evaluations + d.evaluations;
            if better {
                c = d;
            }
            c.evaluations = evals;
            println!(
                "restart: objective {} ({} evaluations in all)",
                c.objective, c.evaluations
            );
            if !better {
                break;
            }
        }
        println!(
            "objective {} after {} evaluations",
            c.objective, c.evaluations
        );
        for (d, v) in DIMS.iter().zip(c.x) {
            println!("{} = {v:.6e}", d.name);
        }
        let m = metrics(&c.params, true).unwrap();
        for ((name, t, _), v) in TERMS.iter().zip(residuals(&m)) {
            println!("{name}: target {t}, got {v:.3}");
        }
        println!(
            "R8 tracking RMS [open, torque, position] {:?}",
            tracking_rms(&c.params).unwrap()
        );
        println!("{m:#?}");
    }

    fn print_sampled(p: &Params) {
        let s = Sampled::gather(p).unwrap();
        println!("R10 met {} shortfall {:.3}", s.met(), s.shortfall());
        for l in &s.loops {
            println!(
                "  {} {} d{}: stable {} PM {:?} GM {:?} / {:?}",
                l.spec.name,
                l.spec.arm,
                l.spec.delay_samples,
                l.stable,
                l.pm_deg,
                l.gm_upper_db,
                l.gm_lower_db
            );
        }
        println!("  contact d1 {:?}", s.contact);
        for t in crate::reproduce::targets(p).unwrap() {
            println!(
                "  {} {}: {} {}",
                t.id,
                if t.met { "met" } else { "NOT met" },
                t.reproduced,
                t.why_not
            );
        }
        println!("{p:#?}");
    }

    fn evals() -> usize {
        std::env::var("CAL_EVALS")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(4000)
    }

    /// Is there one parameter set inside SPEC §7's ranges that meets
    /// R1–R8 and R10? (slow; `cargo test -p sbw-analysis --release
    /// run_joint_calibration -- --ignored --nocapture`)
    #[test]
    #[ignore = "slow: the joint R1-R8 + R10 search"]
    fn run_joint_calibration() {
        let s = Params::start();
        let mut x0 = [0.0; 19];
        x0[..17].copy_from_slice(&R1R7_X);
        x0[17] = 300.0;
        x0[18] = 0.7;
        // The weight of R10 against the R1–R8 terms (default R10_WEIGHT).
        let w: f64 = std::env::var("JOINT_WEIGHT")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(R10_WEIGHT);
        let obj = |p: &Params| match Sampled::gather(p) {
            Ok(e) => objective(p) + w * e.shortfall(),
            Err(_) => 1e6,
        };
        let t = std::time::Instant::now();
        let r = search(
            &JOINT_DIMS,
            &x0,
            &|x| joint_params_from(x, &s),
            &obj,
            evals(),
            1.0 / 512.0,
        );
        println!(
            "joint: objective {} after {} evaluations ({:.1} s)",
            r.objective,
            r.evaluations,
            t.elapsed().as_secs_f64()
        );
        for (d, v) in JOINT_DIMS.iter().zip(r.x) {
            println!("{} = {v:.6e}", d.name);
        }
        print_sampled(&joint_params_from(&r.x, &s));
    }

    /// The controller-only search on the chugh2018 rig (slow; as above,
    /// `run_rig_calibration`).
    #[test]
    #[ignore = "slow: the rig controller search"]
    fn run_rig_calibration() {
        let base = Params::chugh2018();
        let g = base.gains;
        let x0 = match std::env::var("RIG_X0") {
            Ok(v) => {
                let f: Vec<f64> = v.split(',').map(|t| t.trim().parse().unwrap()).collect();
                f.try_into().unwrap()
            }
            Err(_) => [
                80.0,
                1.0,
                g.torque.kp,
                g.torque.ki,
                150.0,
                0.7,
                g.position.kp,
                g.position.kd,
                g.position.ki,
                g.position.kd2,
            ],
        };
        let t = std::time::Instant::now();
        let r = search(
            &RIG_DIMS,
            &x0,
            &|x| rig_params_from(x, &base),
            &objective_rig,
            evals(),
            1.0 / 512.0,
        );
        println!(
            "rig: objective {} after {} evaluations ({:.1} s)",
            r.objective,
            r.evaluations,
            t.elapsed().as_secs_f64()
        );
        for (d, v) in RIG_DIMS.iter().zip(r.x) {
            println!("{} = {v:.6e}", d.name);
        }
        print_sampled(&rig_params_from(&r.x, &base));
    }
}
