//! What the reproduction targets are judged on: the margins, bandwidths
//! and bounds of every loop ([`Metrics`], continuous design, plus the
//! stability of the discrete implementation), the contact margins of
//! `L_d` (24) over [`C_ARM_GRID`], where the open-loop haptic function
//! (10) leaves unity, and the tracking deviation of `ω_mot/M_tb` from
//! `s G_ref` (Fig. 6).

use sbw_core::control::Kind;
use sbw_core::params::Params;

use crate::bandwidth::loop_bandwidth_hz;
use crate::bounds;
use crate::closedloop::contact_margins;
use crate::loops::{Loop, LoopSpec};
use crate::margins::loop_margins;
use crate::tune::C_ARM_GRID;
use crate::{AnalysisError, Arm, Domain};

/// The R5 example of Fig. 5: gains `K_p,θ = 30, K_d,θ = 2, K_i = K_d2 =
/// 0` with the paper's `T_f = 5 ms` (`ω_f = 200 rad/s`, `D_f = 1`), as the
/// claim states it — a preset with another F (the rig's) is judged at the
/// paper's.
#[must_use]
pub fn with_fig5_gains(p: &Params) -> Params {
    let mut q = *p;
    q.reference.omega_f = 200.0;
    q.reference.d_f = 1.0;
    q.gains.position.kp = 30.0;
    q.gains.position.kd = 2.0;
    q.gains.position.ki = 0.0;
    q.gains.position.kd2 = 0.0;
    q
}

/// Everything the targets use (continuous unless named discrete).
#[derive(Clone, Debug, PartialEq)]
pub struct Metrics {
    /// L_O PM \[deg\], [none, rigid].
    pub pm_o: [f64; 2],
    /// L_in_M PM \[deg\].
    pub pm_in_m: [f64; 2],
    /// L_in_M upper GM is infinite, [none, rigid].
    pub gm_inf_in_m: [bool; 2],
    /// L_o_M PM \[deg\].
    pub pm_o_m: [f64; 2],
    /// Torque bandwidth \[Hz\].
    pub bw_torque: [f64; 2],
    /// Position bandwidth, final gains \[Hz\].
    pub bw_pos: [f64; 2],
    /// L_in_theta PM, final gains \[deg\].
    pub pm_in_theta: [f64; 2],
    /// L_o_theta PM, final gains \[deg\].
    pub pm_o_theta: [f64; 2],
    /// Position bandwidth at the Fig. 5 gains \[Hz\].
    pub bw_pos_fig5: [f64; 2],
    /// L_in_theta PM at the Fig. 5 gains \[deg\].
    pub pm_in_theta_fig5: [f64; 2],
    /// Bounds (21), (23), (36), (38) hold, each for both arm settings.
    pub bounds_hold: [bool; 4],
    /// Hinge violation of each bound (0 when it holds, relative otherwise).
    pub bounds_violation: [f64; 4],
    /// Continuous loops all stable.
    pub continuous_stable: bool,
    /// Number of discrete loops (0 delay, both arms) that are unstable.
    pub discrete_d0_unstable: usize,
    /// Number of discrete loops with 1 sample delay that are unstable.
    pub discrete_d1_unstable: usize,
}

fn pm(p: &Params, l: Loop, arm: Arm) -> Result<(f64, bool, bool), AnalysisError> {
    let m = loop_margins(p, &LoopSpec::new(l, arm, Domain::Continuous, 0))?;
    Ok((
        m.pm_deg.unwrap_or(f64::INFINITY),
        m.gm_upper_db.is_none(),
        m.stable,
    ))
}

fn bw(p: &Params, l: Loop, arm: Arm) -> Result<f64, AnalysisError> {
    Ok(loop_bandwidth_hz(p, &LoopSpec::new(l, arm, Domain::Continuous, 0))?.unwrap_or(f64::NAN))
}

pub(crate) fn stable(p: &Params, l: Loop, arm: Arm, d: u32) -> Result<bool, AnalysisError> {
    crate::loops::closed_loop(p, &LoopSpec::new(l, arm, Domain::Discrete, d))?.is_stable()
}

/// Evaluate [`Metrics`]; `with_d1` also counts the 1-delay instabilities.
pub fn metrics(p: &Params, with_d1: bool) -> Result<Metrics, AnalysisError> {
    p.validate()?;
    let q = with_fig5_gains(p);
    let mut m = Metrics {
        pm_o: [0.0; 2],
        pm_in_m: [0.0; 2],
        gm_inf_in_m: [false; 2],
        pm_o_m: [0.0; 2],
        bw_torque: [0.0; 2],
        bw_pos: [0.0; 2],
        pm_in_theta: [0.0; 2],
        pm_o_theta: [0.0; 2],
        bw_pos_fig5: [0.0; 2],
        pm_in_theta_fig5: [0.0; 2],
        bounds_hold: [true; 4],
        bounds_violation: [0.0; 4],
        continuous_stable: true,
        discrete_d0_unstable: 0,
        discrete_d1_unstable: 0,
    };
    for (i, arm) in Arm::ALL.into_iter().enumerate() {
        let mut st = |v: (f64, bool, bool)| {
            m.continuous_stable &= v.2;
            v
        };
        m.pm_o[i] = st(pm(p, Loop::O, arm)?).0;
        let inm = st(pm(p, Loop::InM, arm)?);
        m.pm_in_m[i] = inm.0;
        m.gm_inf_in_m[i] = inm.1;
        m.pm_o_m[i] = st(pm(p, Loop::OM, arm)?).0;
        m.pm_in_theta[i] = st(pm(p, Loop::InTheta, arm)?).0;
        m.pm_o_theta[i] = st(pm(p, Loop::OTheta, arm)?).0;
        m.pm_in_theta_fig5[i] = pm(&q, Loop::InTheta, arm)?.0;
        m.bw_torque[i] = bw(p, Loop::InM, arm)?;
        m.bw_pos[i] = bw(p, Loop::InTheta, arm)?;
        m.bw_pos_fig5[i] = bw(&q, Loop::InTheta, arm)?;
        for l in Loop::ALL {
            if !stable(p, l, arm, 0)? {
                m.discrete_d0_unstable += 1;
            }
            if with_d1 && !stable(p, l, arm, 1)? {
                m.discrete_d1_unstable += 1;
            }
        }
        // Bounds (analytic formulas at the design's values).
        let ki = p.gains.torque.ki;
        let a21 = bounds::ki_m_upper(p, arm);
        let v21 = if ki < a21 { 0.0 } else { ki / a21 - 1.0 + 1e-3 };
        let omega_in = 2.0 * core::f64::consts::PI * m.bw_torque[i];
        let v23 = match bounds::omega_in_lower(p, arm) {
            Some(a) if omega_in.is_finite() && omega_in > a => 0.0,
            Some(a) if omega_in.is_finite() => a / omega_in - 1.0 + 1e-3,
            _ => 1.0,
        };
        let kit = p.gains.position.ki;
        let a36 = bounds::ki_theta_upper(p, arm);
        let v36 = if kit < a36 {
            0.0
        } else {
            kit / a36 - 1.0 + 1e-3
        };
        let kd = p.gains.position.kd;
        let v38 = match bounds::kd_theta_quadratic(p, arm) {
            Some((b, c)) => {
                let f = kd * kd + b * kd + c;
                if f > 0.0 {
                    0.0
                } else {
                    -f / (kd * kd + b.abs() * kd + c.abs()).max(1e-12) + 1e-3
                }
            }
            None => {
                if p.reference.j_ref() > p.plant.j_mot {
                    0.0
                } else {
                    1.0
                }
            }
        };
        for (k, v) in [v21, v23, v36, v38].into_iter().enumerate() {
            m.bounds_violation[k] += v;
            m.bounds_hold[k] &= v == 0.0;
        }
    }
    Ok(m)
}

/// The contact margins of R7: `L_d` (24) PM \[deg\] of the torque and the
/// position controller over [`C_ARM_GRID`], `[kind][arm][c]` (180 without
/// a crossover, −180 when `1 + L_d = 0` has an unstable root).
pub fn contact_pms(p: &Params) -> Result<[[[f64; 5]; 2]; 2], AnalysisError> {
    let mut out = [[[0.0; 5]; 2]; 2];
    for (k, kind) in [Kind::Torque, Kind::Position].into_iter().enumerate() {
        for (a, arm) in Arm::ALL.into_iter().enumerate() {
            for (c, &c_arm) in C_ARM_GRID.iter().enumerate() {
                let mut q = *p;
                q.arm.c_arm = c_arm;
                let m = contact_margins(&q, kind, arm)?;
                out[k][a][c] = if m.stable {
                    m.pm_deg.unwrap_or(180.0)
                } else {
                    -180.0
                };
            }
        }
    }
    Ok(out)
}

/// Frequencies of the R8 tracking check: the driver's steering excitation
/// range above 2 Hz, 2–5 Hz (the paper, §III.B: "up to 4–5 Hz"),
/// log-spaced \[Hz\].
pub const R8_HZ: (f64, f64, usize) = (2.0, 5.0, 13);

/// The band above the excitation range, 5–10 Hz, reported beside R8 but
/// not judged \[Hz\].
pub const R8_HIGH_HZ: (f64, f64, usize) = (5.0, 10.0, 13);

/// How far `ω_mot/M_tb` of one controller is from the reference's
/// `s G_ref` over a band (continuous, rigid arm; the motor-side forms make
/// it independent of the arm).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackingDeviation {
    /// RMS of `20 log10 |H/(s G_ref)|` over the band \[dB\].
    pub mag_db: f64,
    /// RMS of `∠(H/(s G_ref))` over the band \[deg\].
    pub phase_deg: f64,
}

/// [`TrackingDeviation`] of `[open, torque, position]` over `n` log-spaced
/// frequencies in `[lo, hi]` \[Hz\].
pub fn tracking_deviation(
    p: &Params,
    (lo, hi, n): (f64, f64, usize),
) -> Result<[TrackingDeviation; 3], AnalysisError> {
    let r = sbw_core::reference::Reference::new(&p.reference)?;
    let omegas: Vec<f64> = (0..n)
        .map(|i| 2.0 * core::f64::consts::PI * lo * (hi / lo).powf(i as f64 / (n - 1) as f64))
        .collect();
    let mut out = [TrackingDeviation {
        mag_db: 0.0,
        phase_deg: 0.0,
    }; 3];
    for (k, kind) in [Kind::OpenLoop, Kind::Torque, Kind::Position]
        .into_iter()
        .enumerate()
    {
        let t = crate::closedloop::tracking(p, kind, Arm::Rigid, Domain::Continuous, 0, &omegas)?;
        let (mut m2, mut p2) = (0.0, 0.0);
        for (tr, &w) in t.iter().zip(&omegas) {
            let s = nalgebra::Complex::new(0.0, w);
            // ln(H/H_ref) = ln|·| + j∠(·): magnitude and phase deviation.
            let d = (tr.omega_per_m_tb / (s * r.g_ref(s))).ln();
            m2 += d.re * d.re;
            p2 += d.im * d.im;
        }
        out[k] = TrackingDeviation {
            mag_db: 20.0 / core::f64::consts::LN_10 * (m2 / n as f64).sqrt(),
            phase_deg: (p2 / n as f64).sqrt().to_degrees(),
        };
    }
    Ok(out)
}

/// Length of the simulated runs of [`time_tracking_error`] \[s\].
pub const R8_SIM_SECONDS: f64 = 20.0;

/// R8's time-domain part: the RMS tracking error `θ_mot − G_ref M_tb` in
/// percent of the RMS reference, `[open, torque, position]`, from a
/// simulated run per controller with `sbw simulate`'s default scenario
/// (hands on with the arm impedance (4), the 0.2–10 Hz multisine, exact
/// ZOH plant at 1 kHz, no delay, seed 0) of [`R8_SIM_SECONDS`].
pub fn time_tracking_error(p: &Params) -> Result<[f64; 3], AnalysisError> {
    use crate::sim::scenario::ControllerChoice;
    let mut out = [0.0; 3];
    for (k, controller) in [
        ControllerChoice::Open,
        ControllerChoice::Torque,
        ControllerChoice::Position,
    ]
    .into_iter()
    .enumerate()
    {
        let sc = crate::sim::Scenario {
            controller,
            duration: R8_SIM_SECONDS,
            ..crate::sim::Scenario::default()
        };
        let bad = AnalysisError::Unsupported {
            what: "the R8 simulation could not be built or measured",
        };
        let mut sim = sc.build::<f64>(p).map_err(|_| bad)?;
        let trace = crate::sim::run(&mut sim, sc.periods(p.ts), |_, _| {}, |_, _| {});
        let m = crate::sim::metrics(&trace, p).map_err(|_| bad)?;
        out[k] = 100.0 * m.rms_tracking_error / m.rms_reference;
    }
    Ok(out)
}

/// The magnitude band of [`super::UNITY_TOL`] in dB: `||H| − 1| ≤ 0.1` is
/// `−0.92 … +0.83 dB`; the larger side \[dB\] (reported, not judged).
pub const R2_DB: f64 = 0.8278537031645007;
/// R2 is met when (10) leaves unity in this range \[Hz\] ("above 2 Hz",
/// and before the pinion mode's 3 Hz).
pub const R2_HZ: (f64, f64) = (2.0, 3.0);

/// Where the open-loop reference haptic function (10) leaves unity, on an
/// 801-point log grid over 0.1–50 Hz: `(magnitude, complex)`, the first
/// frequency \[Hz\] with `||H| − 1| > 0.1` (as Fig. 6(c) plots it)
/// and the first with `|H − 1| > 0.1` (phase included); NaN when never.
pub fn r2_departure(p: &Params) -> Result<(f64, f64), AnalysisError> {
    let (mut leave, mut leave_c) = (f64::NAN, f64::NAN);
    for i in 0..=800 {
        let hz = 0.1 * 500f64.powf(f64::from(i) / 800.0);
        let t = crate::closedloop::motor_side(p, Kind::OpenLoop, 2.0 * core::f64::consts::PI * hz)?;
        if leave_c.is_nan() && (t.haptic - nalgebra::Complex::new(1.0, 0.0)).norm() > 0.1 {
            leave_c = hz;
        }
        if (t.haptic.norm() - 1.0).abs() > super::UNITY_TOL {
            leave = hz;
            break;
        }
    }
    Ok((leave, leave_c))
}
