//! Typed parameters of the plant, the driver's arm, the steering-feel
//! reference, the controller gains and the sample time (SPEC §2, §7).
//!
//! All parameters are `f64` design values. [`Params::validate`] runs once,
//! outside the control loop, and returns a [`ParamError`] naming the field and
//! the reason; nothing downstream re-checks (the per-sample code is
//! infallible, see the crate docs).
//!
//! ```
//! use sbw_core::params::{Params, ParamError};
//!
//! let mut p = Params::start();
//! assert!(p.validate().is_ok());
//! p.plant.j_mot = -0.004;
//! let e = p.validate().unwrap_err();
//! assert_eq!(e, ParamError::NotPositive { field: "j_mot" });
//! assert_eq!(e.to_string(), "parameter `j_mot` must be > 0");
//! ```

use core::fmt;

use crate::poly;

#[cfg(feature = "toml")]
pub mod file;
#[cfg(feature = "toml")]
pub mod safety_file;

/// Mechanical parameters of the force-feedback system, eqs. (1)–(3).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlantParams {
    /// Steering-wheel inertia J_s [kg m²], > 0.
    pub j_s: f64,
    /// Steering viscous damping b_s \[Nms/rad\], ≥ 0.
    pub b_s: f64,
    /// Torsion-bar stiffness c_tb \[Nm/rad\], > 0.
    pub c_tb: f64,
    /// Torsion-bar damping k_tb \[Nms/rad\], ≥ 0.
    pub k_tb: f64,
    /// Feedback-motor inertia J_mot [kg m²], > 0.
    pub j_mot: f64,
    /// Feedback-motor viscous damping b_mot \[Nms/rad\], ≥ 0.
    pub b_mot: f64,
}

/// The driver's arm, eq. (4) and the rigid coupling `J_arm θ̈_s = M_arm − M_s`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmParams {
    /// Arm inertia J_arm [kg m²] rigidly on the wheel (max co-contraction), ≥ 0.
    pub j_arm: f64,
    /// Muscle stiffness c_arm \[Nm/rad\], ≥ 0.
    pub c_arm: f64,
    /// Muscle damping k_arm \[Nms/rad\], ≥ 0.
    pub k_arm: f64,
}

/// The steering-feel reference (7) and the filter F of (8).
///
/// `G_ref(s) = (b2 s² + b1 s + b0) / (a4 s⁴ + a3 s³ + a2 s² + a1 s + a0)` with
/// `num = [b2, b1, b0]`, `den = [a4, a3, a2, a1, a0]` (highest power first, as
/// scipy and python-control write them), and
/// `F(s) = ω_f² / (s² + 2 D_f ω_f s + ω_f²)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReferenceParams {
    /// Numerator `[b2, b1, b0]`, highest power first; `b2 > 0`.
    pub num: [f64; 3],
    /// Denominator `[a4, a3, a2, a1, a0]`, highest power first; `a4 > 0`.
    pub den: [f64; 5],
    /// Filter natural frequency ω_f \[rad/s\] (default 200, T_f = 5 ms), > 0.
    pub omega_f: f64,
    /// Filter damping ratio D_f (default 1, critical), > 0.
    pub d_f: f64,
}

/// Torque-controller gains of `G_Fb,M = K_p,M + K_i,M / s` (13), and the
/// optional filter `H` on the measured torsion-bar torque.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TorqueGains {
    /// K_p,M \[-\], ≥ 0.
    pub kp: f64,
    /// K_i,M \[1/s\], ≥ 0.
    pub ki: f64,
    /// `None`: the paper's plain PI (13) on `M_tb,ref − M_tb`. `Some`:
    /// the law acts on `M_tb,ref − H M_tb` (**beyond the paper**; see
    /// [`FeedbackFilter`]).
    pub filter: Option<FeedbackFilter>,
}

/// A second-order filter `H(s)` on the measured torsion-bar torque of
/// torque control, `M_mot = (K_p,M + K_i,M/s)(M_tb,ref − H M_tb)`
/// (**beyond the paper**, whose law (13) has `H = 1`).
///
/// Why: the inner loop `L_in,M = C_M H P_tb` (20) gain-crosses on the
/// lightly damped motor-side torsion-bar mode (`≈ √(c_tb/J_mot)`), where
/// the ZOH's half period and one sample of bus delay take 50–70° of phase
/// at 1 kHz. `H` either attenuates the loop above the wanted bandwidth
/// (low-pass) or removes the mode's peak (notch), so that the PI keeps a
/// useful bandwidth with margins at one sample of delay. `H(0) = 1`, so the
/// static behaviour (`M_tb → M_tb,ref`) is the paper's.
///
/// Discrete: the bilinear transform pre-warped at `omega` (the corner or
/// the notch lands exactly there), stepped as a state-variable filter
/// ([`crate::filter::Svf`]) — the same coefficients the analysis uses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FeedbackFilter {
    /// `ω² / (s² + 2ζω s + ω²)`.
    LowPass {
        /// Corner ω \[rad/s\], > 0 and below π/T_s.
        omega: f64,
        /// Damping ratio ζ, > 0.
        zeta: f64,
    },
    /// `(s² + 2ζ_z ω s + ω²) / (s² + 2ζ_p ω s + ω²)`: depth `ζ_z/ζ_p` at
    /// ω, width set by `ζ_p`.
    Notch {
        /// Notch frequency ω \[rad/s\], > 0 and below π/T_s.
        omega: f64,
        /// Numerator damping ζ_z, ≥ 0 (0: a zero of transmission at ω).
        zeta_z: f64,
        /// Denominator damping ζ_p, > 0.
        zeta_p: f64,
    },
}

impl FeedbackFilter {
    /// The TOML / Python name of the kind: `lowpass` or `notch`.
    #[must_use]
    pub const fn kind(&self) -> &'static str {
        match self {
            FeedbackFilter::LowPass { .. } => "lowpass",
            FeedbackFilter::Notch { .. } => "notch",
        }
    }

    /// The centre frequency ω \[rad/s\].
    #[must_use]
    pub const fn omega(&self) -> f64 {
        match *self {
            FeedbackFilter::LowPass { omega, .. } | FeedbackFilter::Notch { omega, .. } => omega,
        }
    }

    /// The damping ratios as the TOML and Python tables name them:
    /// `(zeta, zeta_z, zeta_p)`, `Some` where the kind has the key.
    #[must_use]
    pub const fn zetas(&self) -> (Option<f64>, Option<f64>, Option<f64>) {
        match *self {
            FeedbackFilter::LowPass { zeta, .. } => (Some(zeta), None, None),
            FeedbackFilter::Notch { zeta_z, zeta_p, .. } => (None, Some(zeta_z), Some(zeta_p)),
        }
    }

    /// `(num, den)` of `H(s)`, `[s², s¹, s⁰]` each.
    #[must_use]
    pub fn polynomials(&self) -> ([f64; 3], [f64; 3]) {
        match *self {
            FeedbackFilter::LowPass { omega, zeta } => (
                [0.0, 0.0, omega * omega],
                [1.0, 2.0 * zeta * omega, omega * omega],
            ),
            FeedbackFilter::Notch {
                omega,
                zeta_z,
                zeta_p,
            } => (
                [1.0, 2.0 * zeta_z * omega, omega * omega],
                [1.0, 2.0 * zeta_p * omega, omega * omega],
            ),
        }
    }

    /// Check every field (see [`ParamError`]); `ts` for the Nyquist bound.
    pub fn validate(&self, ts: f64) -> Result<(), ParamError> {
        match *self {
            FeedbackFilter::LowPass { omega, zeta } => {
                positive("gains.torque.filter.omega", omega)?;
                positive("gains.torque.filter.zeta", zeta)?;
            }
            FeedbackFilter::Notch {
                omega,
                zeta_z,
                zeta_p,
            } => {
                positive("gains.torque.filter.omega", omega)?;
                non_negative("gains.torque.filter.zeta_z", zeta_z)?;
                positive("gains.torque.filter.zeta_p", zeta_p)?;
            }
        }
        if finite("ts", ts)? > 0.0 && self.omega() * ts >= core::f64::consts::PI {
            return Err(ParamError::AboveNyquist {
                field: "gains.torque.filter.omega",
            });
        }
        Ok(())
    }
}

/// Position-controller gains of (29):
/// `M_mot = (K_p + K_i/s + F(s)(K_d s + K_d2 s²)) (θ_mot − θ_mot,ref)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PositionGains {
    /// K_p,θ \[Nm/rad\], ≥ 0.
    pub kp: f64,
    /// K_d,θ \[Nms/rad\], ≥ 0.
    pub kd: f64,
    /// K_i,θ [Nm/(rad s)], ≥ 0.
    pub ki: f64,
    /// K_d2,θ \[Nms²/rad\], ≥ 0.
    pub kd2: f64,
}

/// Gains of both closed-loop controllers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gains {
    /// Torque control (13).
    pub torque: TorqueGains,
    /// Position control (25), (29).
    pub position: PositionGains,
}

/// Everything a design needs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params {
    /// Plant (1)–(3).
    pub plant: PlantParams,
    /// Driver's arm (4).
    pub arm: ArmParams,
    /// Reference (7), (8).
    pub reference: ReferenceParams,
    /// Controller gains.
    pub gains: Gains,
    /// Controller period T_s \[s\], > 0 (default 1 ms).
    pub ts: f64,
}

/// Why a parameter set was rejected. Each variant names the field with the
/// key used in TOML files and in the Python dicts (`j_mot`,
/// `reference.den`, `gains.torque.ki`, …).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParamError {
    /// NaN or ±∞.
    NonFinite {
        /// Offending field.
        field: &'static str,
    },
    /// Must be strictly positive (an inertia, a stiffness, a period).
    NotPositive {
        /// Offending field.
        field: &'static str,
    },
    /// Must be ≥ 0 (a damping, a gain).
    Negative {
        /// Offending field.
        field: &'static str,
    },
    /// The reference denominator is not Hurwitz: `G_ref` would be unstable.
    NotHurwitz {
        /// Offending field.
        field: &'static str,
    },
    /// The reference numerator has a zero in the closed right half-plane:
    /// the reference inverse `G_ref⁻¹F` (8) would be unstable.
    NotMinimumPhase {
        /// Offending field.
        field: &'static str,
    },
    /// A frequency at or above the Nyquist frequency π/T_s: its pre-warped
    /// bilinear transform does not exist.
    AboveNyquist {
        /// Offending field.
        field: &'static str,
    },
}

impl ParamError {
    /// The offending field's key.
    #[must_use]
    pub const fn field(&self) -> &'static str {
        match *self {
            ParamError::NonFinite { field }
            | ParamError::NotPositive { field }
            | ParamError::Negative { field }
            | ParamError::NotHurwitz { field }
            | ParamError::NotMinimumPhase { field }
            | ParamError::AboveNyquist { field } => field,
        }
    }
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            ParamError::NonFinite { field } => write!(f, "parameter `{field}` is not finite"),
            ParamError::NotPositive { field } => write!(f, "parameter `{field}` must be > 0"),
            ParamError::Negative { field } => write!(f, "parameter `{field}` must be >= 0"),
            ParamError::NotHurwitz { field } => write!(
                f,
                "parameter `{field}`: the reference denominator is not Hurwitz (G_ref unstable)"
            ),
            ParamError::NotMinimumPhase { field } => write!(
                f,
                "parameter `{field}`: the reference numerator has a zero with Re >= 0 \
                 (the reference inverse G_ref^-1 F would be unstable)"
            ),
            ParamError::AboveNyquist { field } => write!(
                f,
                "parameter `{field}` is at or above the Nyquist frequency pi/ts"
            ),
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for ParamError {}

fn finite(field: &'static str, v: f64) -> Result<f64, ParamError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(ParamError::NonFinite { field })
    }
}

fn positive(field: &'static str, v: f64) -> Result<(), ParamError> {
    if finite(field, v)? > 0.0 {
        Ok(())
    } else {
        Err(ParamError::NotPositive { field })
    }
}

fn non_negative(field: &'static str, v: f64) -> Result<(), ParamError> {
    if finite(field, v)? >= 0.0 {
        Ok(())
    } else {
        Err(ParamError::Negative { field })
    }
}

impl PlantParams {
    /// Check every field (see [`ParamError`]).
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("j_s", self.j_s)?;
        non_negative("b_s", self.b_s)?;
        positive("c_tb", self.c_tb)?;
        non_negative("k_tb", self.k_tb)?;
        positive("j_mot", self.j_mot)?;
        non_negative("b_mot", self.b_mot)
    }
}

impl ArmParams {
    /// Check every field (see [`ParamError`]).
    pub fn validate(&self) -> Result<(), ParamError> {
        non_negative("j_arm", self.j_arm)?;
        non_negative("c_arm", self.c_arm)?;
        non_negative("k_arm", self.k_arm)
    }
}

impl ReferenceParams {
    /// Build the reference from its modal description, the form SPEC §3
    /// uses for the defaults:
    ///
    /// `G_ref = (1/J_ref)(s² + 2ζ_z ω_z s + ω_z²) / ((s² + 2ζ_1 ω_1 s + ω_1²)(s² + 2ζ_2 ω_2 s + ω_2²))`
    ///
    /// with `ω_z² = J_ref ω_1² ω_2² / c_ref` so that `G_ref(0) = 1/c_ref`. The
    /// high-frequency inertia is `J_ref = a4/b2`, the static stiffness
    /// `c_ref = a0/b0`. Frequencies in Hz, the filter F at `omega_f`, `d_f`.
    #[allow(clippy::too_many_arguments)]
    #[must_use]
    pub fn from_modes(
        j_ref: f64,
        c_ref: f64,
        yaw_hz: f64,
        yaw_zeta: f64,
        pinion_hz: f64,
        pinion_zeta: f64,
        zeta_z: f64,
        omega_f: f64,
        d_f: f64,
    ) -> Self {
        let w1 = 2.0 * core::f64::consts::PI * yaw_hz;
        let w2 = 2.0 * core::f64::consts::PI * pinion_hz;
        let wz2 = j_ref * w1 * w1 * w2 * w2 / c_ref;
        let wz = libm::sqrt(wz2);
        let num = [1.0 / j_ref, 2.0 * zeta_z * wz / j_ref, wz2 / j_ref];
        // (s² + p1 s + p0)(s² + q1 s + q0)
        let (p1, p0) = (2.0 * yaw_zeta * w1, w1 * w1);
        let (q1, q0) = (2.0 * pinion_zeta * w2, w2 * w2);
        let den = [1.0, p1 + q1, p0 + q0 + p1 * q1, p1 * q0 + q1 * p0, p0 * q0];
        ReferenceParams {
            num,
            den,
            omega_f,
            d_f,
        }
    }

    /// High-frequency reference inertia `J_ref = a4 / b2` (SPEC §3, (17)).
    #[must_use]
    pub fn j_ref(&self) -> f64 {
        self.den[0] / self.num[0]
    }

    /// Static reference stiffness `c_ref = a0 / b0` (SPEC §3, (17)).
    #[must_use]
    pub fn c_ref(&self) -> f64 {
        self.den[4] / self.num[2]
    }

    /// Reference damping `b_ref` of the simplified inverse (17),
    /// `G_ref⁻¹ ≈ J_ref s² + b_ref s + c_ref`: the first-order Taylor
    /// coefficient of `1/G_ref` at `s = 0`, `(a1 b0 − a0 b1) / b0²`.
    #[must_use]
    pub fn b_ref(&self) -> f64 {
        let b0 = self.num[2];
        (self.den[3] * b0 - self.den[4] * self.num[1]) / (b0 * b0)
    }

    /// Check every field (see [`ParamError`]): finite coefficients, positive
    /// leading coefficients, a Hurwitz denominator (stable `G_ref`) and a
    /// Hurwitz numerator (stable `G_ref⁻¹F`), a positive filter.
    pub fn validate(&self) -> Result<(), ParamError> {
        for &v in &self.num {
            finite("reference.num", v)?;
        }
        for &v in &self.den {
            finite("reference.den", v)?;
        }
        positive("reference.num", self.num[0])?;
        positive("reference.den", self.den[0])?;
        if !poly::is_hurwitz(&self.den) {
            return Err(ParamError::NotHurwitz {
                field: "reference.den",
            });
        }
        if !poly::is_hurwitz(&self.num) {
            return Err(ParamError::NotMinimumPhase {
                field: "reference.num",
            });
        }
        positive("reference.omega_f", self.omega_f)?;
        positive("reference.d_f", self.d_f)
    }
}

impl TorqueGains {
    /// Check every field (see [`ParamError`]).
    pub fn validate(&self) -> Result<(), ParamError> {
        non_negative("gains.torque.kp", self.kp)?;
        non_negative("gains.torque.ki", self.ki)
    }
}

impl PositionGains {
    /// Check every field (see [`ParamError`]).
    pub fn validate(&self) -> Result<(), ParamError> {
        non_negative("gains.position.kp", self.kp)?;
        non_negative("gains.position.kd", self.kd)?;
        non_negative("gains.position.ki", self.ki)?;
        non_negative("gains.position.kd2", self.kd2)
    }
}

/// Names of the built-in presets, for [`Params::preset`].
pub const PRESETS: &[&str] = &["start", "chugh2018", "rig"];

/// The preset for a real rig, the one `sbw run` and `sbw demo` use by
/// default: [`Params::rig`], stable with margins in the sampled loop with
/// one sample of bus delay.
pub const RIG_PRESET: &str = "rig";

/// The preset the analysis commands (`sbw analyze`, `simulate`, `tune`,
/// `identify`, `params`) use when given neither `--params` nor
/// `--preset`: the calibrated `chugh2018`, the paper's continuous figures.
/// Its sampled loop with one sample of delay is **unstable** (R10); the
/// commands that drive a rig (`sbw run`, `sbw demo`) default to
/// [`RIG_PRESET`] instead. `start` is SPEC §7's uncalibrated starting
/// point.
pub const DEFAULT_PRESET: &str = "chugh2018";

impl Params {
    /// The SPEC §7 starting point: representative plant, arm and reference
    /// values (the paper publishes none of its own), torque gains
    /// `K_p,M = 1, K_i,M = 110` and the Fig. 5 position example
    /// `K_p,θ = 30, K_d,θ = 2`, at `T_s = 1 ms`.
    #[must_use]
    pub fn start() -> Self {
        Params {
            plant: PlantParams {
                j_s: 0.04,
                b_s: 0.015,
                c_tb: 1000.0,
                k_tb: 0.5,
                j_mot: 0.0045,
                b_mot: 0.09,
            },
            arm: ArmParams {
                j_arm: 0.07,
                c_arm: 50.0,
                k_arm: 2.0,
            },
            // J_ref 0.06, c_ref 12 Nm/rad, yaw 1.2 Hz ζ 0.5, pinion 2.5 Hz ζ 0.35, ζ_z 0.6.
            reference: ReferenceParams::from_modes(
                0.06, 12.0, 1.2, 0.5, 2.5, 0.35, 0.6, 200.0, 1.0,
            ),
            gains: Gains {
                torque: TorqueGains {
                    kp: 1.0,
                    ki: 110.0,
                    filter: None,
                },
                position: PositionGains {
                    kp: 30.0,
                    kd: 2.0,
                    ki: 0.0,
                    kd2: 0.0,
                },
            },
            ts: 0.001,
        }
    }

    /// The calibrated reproduction preset: plant, reference and gains
    /// chosen inside the SPEC §7 physical ranges so that the *continuous*
    /// design reproduces the paper's reported figures R1–R7 (Chugh et al.
    /// 2018, §III). **The paper publishes no parameters**; these numbers are
    /// a fit, not the rig's values.
    ///
    /// Provenance (2026-12-12): `sbw_analysis::calibrate`.
    /// Objective: weighted sum of squared normalised residuals
    /// `Σ ((value − target)/scale)²` over the 15 terms of
    /// `calibrate::TERMS` (R1 L_O PM 45°; R3 L_in_M PM 35°, torque
    /// bandwidth 12 Hz, L_o_M PM 32°; R4 torque 12 Hz both arms, position
    /// 10 → 4 Hz; R5 drops 7 Hz / 10° at K_p,θ = 30, K_d,θ = 2; R6
    /// L_in_θ PM 42°/75°, bandwidth 5/10 Hz, L_o_θ PM 75°), plus hinge
    /// penalties for (21), (23), (36), (38), a finite L_in_M gain margin and
    /// +100 per discrete (1 ms ZOH, 0 delay) loop that is unstable. Method:
    /// deterministic coordinate search over 17 log-mapped dimensions
    /// (`calibrate::DIMS`) from `start`, 3235 evaluations, objective 3.97;
    /// re-run with `cargo test -p sbw-core --release run_calibration --
    /// --ignored --nocapture` (`CAL_EVALS=12000`). Residuals (reproduced vs
    /// target): L_O PM 45.5/44.5° (45); L_in_M PM 38.2/35.0° (35), GM ∞;
    /// L_o_M 30.8/30.1° (32); torque bandwidth 11.2/12.7 Hz (12);
    /// position bandwidth 9.8/4.6 Hz (10; 4 and 5); R5 drops 6.9 Hz / 9.3°
    /// (7 / 10); L_in_θ PM 75.0/42.2° (75/42); L_o_θ PM 71.0/70.1° (75);
    /// (21), (23), (36), (38) hold (values: hands off / rigid arm).
    /// `c_arm`, `k_arm`, the reference damping ratios (yaw 0.5, pinion
    /// 0.35, ζ_z 0.6), `ω_f = 200`, `D_f = 1` and `T_s = 1 ms` are
    /// `start`'s.
    ///
    /// Judged with the one tolerance rule of `docs/reproduction.md` (PM
    /// ±3°, bandwidth ±1 Hz, unity `|H/H_ref − 1| ≤ 0.1`), R1, R4, R5, R7
    /// are met; R3 is partly met (hands-off `L_in,M` PM 38.2°, 3.2° off),
    /// R6 partly (`L_o,θ` 71.0 / 70.1°, 4.0 / 4.9° off), R2 partly ((10)
    /// leaves unity in magnitude and phase at 1.21 Hz, below 2 Hz), R8
    /// partly (the magnitude ordering over 2–5 Hz holds; with the phase,
    /// and in the simulated time-domain tracking error — open 16.0 %,
    /// torque 25.2 %, position 26.0 % — the open loop tracks best).
    ///
    /// **Not for a rig:** R10 fails. Without delay the discrete margins are
    /// far below the continuous ones (`L_O` 22–23°, `L_in,M` 19–22°,
    /// `L_o,M` 6.1–6.8°), and with one sample of command delay `L_O`,
    /// `L_in,M` and `L_o,M` are unstable: `sbw simulate --delay 1` runs the
    /// open loop and torque control in a ±7.5 Nm limit cycle (6.5 / 7.0 Nm
    /// RMS above 40 Hz). Use [`Params::rig`] on hardware.
    ///
    /// Range edges: `b_s` = 0.5 (SPEC §7's maximum; (23) holds only
    /// because of it), yaw 1.0 Hz (the minimum), pinion 3.0 Hz (the
    /// maximum) — the search ended there; the paper gives no
    /// values to say whether its rig is like that.
    #[must_use]
    pub fn chugh2018() -> Self {
        let j_mot = 4.769580e-3;
        Params {
            plant: PlantParams {
                j_s: 3.501738e-2,
                b_s: 5.000000e-1,
                c_tb: 9.008016e2,
                k_tb: 5.000000e-1,
                j_mot,
                b_mot: 1.837691e-1,
            },
            arm: ArmParams {
                j_arm: 9.768152e-2,
                c_arm: 50.0,
                k_arm: 2.0,
            },
            // J_ref = 10.66417 J_mot, c_ref 23.04 Nm/rad, yaw 1 Hz, pinion 3 Hz.
            reference: ReferenceParams::from_modes(
                1.066417e1 * j_mot,
                2.304151e1,
                1.0,
                0.5,
                3.0,
                0.35,
                0.6,
                200.0,
                1.0,
            ),
            gains: Gains {
                torque: TorqueGains {
                    kp: 9.267573e-1,
                    ki: 1.126107e2,
                    filter: None,
                },
                position: PositionGains {
                    kp: 4.964613e1,
                    kd: 2.029913e0,
                    ki: 2.520942e2,
                    kd2: 1.333521e-2,
                },
            },
            ts: 0.001,
        }
    }

    /// The robust rig preset: `chugh2018`'s plant, arm and reference
    /// modes (the same rig and the same steering feel `G_ref`) with a
    /// controller designed for the loop a rig runs — the exact-ZOH plant at
    /// 1 kHz and **one sample of command delay** (a CAN round trip). Every
    /// loop of SPEC §5, arm none and rigid, is stable at 0 and 1 sample of
    /// delay with PM ≥ 33° and |GM| ≥ 7 dB, and contact stability (24)
    /// holds in the sampled loop over `c_arm` 0–100 (R10; `chugh2018`
    /// meets neither).
    ///
    /// What changes against `chugh2018`, and what it costs:
    /// - `F` (8) at `ω_f = 85.0 rad/s`, `D_f = 1.21` (T_f = 11.8 ms, not
    ///   the paper's 5 ms): `G_ref⁻¹F`'s high-frequency stiffness
    ///   `J_ref ω_f²` is 5.5× lower, which takes `L_O` and `L_o,M` off the
    ///   motor-side torsion-bar mode (≈ 69 Hz) where one sample of delay
    ///   costs 37°. R1 (45° at T_f = 5 ms) is therefore not reproduced.
    /// - Torque control gets the feedback low-pass `H` on `M_tb`
    ///   (`ω = 110 rad/s`, `ζ = 1.49`; **beyond the paper**), with
    ///   `K_p,M = 0.787`, `K_i,M = 99.4`: a plain PI (13) reaches R10's
    ///   margins only at `K_p,M ≤ 0.2` (≈ 4 Hz bandwidth). Continuous torque
    ///   bandwidth 14.1 / 15.3 Hz (none / rigid).
    /// - Position gains `K_p,θ = 59.6`, `K_d,θ = 1.32`, `K_d2,θ = 0.0365`,
    ///   `K_i,θ = 0.1` (the search's lower bound: an integral adds phase lag
    ///   the delayed loop cannot afford; the position loop holds the wheel
    ///   through `K_p,θ`).
    ///
    /// Range edges: `ζ` of `H` (1.49 of the searched 0.3–1.5) and `K_i,θ`
    /// (0.1, the lower bound) sit at an edge of the search; the plant's
    /// `b_s` = 0.5 (SPEC §7's maximum) is `chugh2018`'s.
    ///
    /// Provenance (2026-12-23): `sbw_analysis::calibrate::search` over
    /// `RIG_DIMS` with `objective_rig` (the R1–R8 objective plus 100 × the
    /// shortfall of every sampled loop against PM 33°, |GM| 7 dB), two
    /// runs, 6000 evaluations at most; re-run with `cargo test -p
    /// sbw-analysis --release run_rig_calibration -- --ignored
    /// --nocapture`. `docs/reproduction.md` (`sbw analyze --preset rig`)
    /// lists which of R1–R8 it keeps.
    #[must_use]
    pub fn rig() -> Self {
        let mut p = Self::chugh2018();
        p.reference.omega_f = 8.500720e1;
        p.reference.d_f = 1.205416e0;
        p.gains = Gains {
            torque: TorqueGains {
                kp: 7.867123e-1,
                ki: 9.936871e1,
                filter: Some(FeedbackFilter::LowPass {
                    omega: 1.102159e2,
                    zeta: 1.490599e0,
                }),
            },
            position: PositionGains {
                kp: 5.956029e1,
                kd: 1.319790e0,
                ki: 1.000000e-1,
                kd2: 3.651740e-2,
            },
        };
        p
    }

    /// A built-in preset by name (see [`PRESETS`]).
    #[must_use]
    pub fn preset(name: &str) -> Option<Self> {
        match name {
            "start" => Some(Self::start()),
            "chugh2018" => Some(Self::chugh2018()),
            "rig" => Some(Self::rig()),
            _ => None,
        }
    }

    /// Check every field (see [`ParamError`]), including that the filter
    /// frequency lies below the Nyquist frequency of `ts`.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.plant.validate()?;
        self.arm.validate()?;
        self.reference.validate()?;
        self.gains.torque.validate()?;
        self.gains.position.validate()?;
        positive("ts", self.ts)?;
        if let Some(f) = &self.gains.torque.filter {
            f.validate(self.ts)?;
        }
        if self.reference.omega_f * self.ts >= core::f64::consts::PI {
            return Err(ParamError::AboveNyquist {
                field: "reference.omega_f",
            });
        }
        Ok(())
    }

    /// The wheel-side inertia `J_w` of a configuration (SPEC §2):
    /// `J_s` hands-off, `J_s + J_arm` hands-on.
    #[must_use]
    pub fn j_w(&self, hands_on: bool) -> f64 {
        if hands_on {
            self.plant.j_s + self.arm.j_arm
        } else {
            self.plant.j_s
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn start_reference_matches_spec_coefficients() {
        // SPEC §7 lists the start coefficients computed independently.
        let r = Params::start().reference;
        let b = [16.6667, 167.4927, 1168.9091];
        let a = [1.0, 18.5354, 386.4937, 2485.4631, 14026.9091];
        for (x, y) in r.num.iter().zip(b) {
            assert!((x - y).abs() / y < 5e-6, "{x} vs {y}");
        }
        for (x, y) in r.den.iter().zip(a) {
            assert!((x - y).abs() / y < 5e-6, "{x} vs {y}");
        }
        assert!((r.j_ref() - 0.06).abs() < 1e-12);
        assert!((r.c_ref() - 12.0).abs() < 1e-9);
    }

    #[test]
    fn b_ref_is_the_linear_taylor_term_of_the_inverse() {
        let r = Params::start().reference;
        let h = 1e-4;
        let inv = |s: f64| {
            let n = r.num[0] * s * s + r.num[1] * s + r.num[2];
            let d = r.den.iter().fold(0.0, |acc, &c| acc * s + c);
            d / n
        };
        let fd = (inv(h) - inv(-h)) / (2.0 * h);
        assert!((fd - r.b_ref()).abs() < 1e-6 * r.b_ref().abs());
    }

    #[test]
    fn each_bad_field_is_named() {
        let base = Params::start();
        type Case = (fn(&mut Params), ParamError);
        let cases: [Case; 12] = [
            (
                |p| p.plant.j_s = 0.0,
                ParamError::NotPositive { field: "j_s" },
            ),
            (
                |p| p.plant.b_s = -1.0,
                ParamError::Negative { field: "b_s" },
            ),
            (
                |p| p.plant.c_tb = f64::NAN,
                ParamError::NonFinite { field: "c_tb" },
            ),
            (
                |p| p.plant.k_tb = -0.1,
                ParamError::Negative { field: "k_tb" },
            ),
            (
                |p| p.plant.j_mot = f64::INFINITY,
                ParamError::NonFinite { field: "j_mot" },
            ),
            (
                |p| p.arm.j_arm = -0.01,
                ParamError::Negative { field: "j_arm" },
            ),
            (
                |p| p.reference.den[3] = -1.0,
                ParamError::NotHurwitz {
                    field: "reference.den",
                },
            ),
            (
                |p| p.reference.num[1] = -1.0,
                ParamError::NotMinimumPhase {
                    field: "reference.num",
                },
            ),
            (
                |p| p.reference.d_f = 0.0,
                ParamError::NotPositive {
                    field: "reference.d_f",
                },
            ),
            (
                |p| p.gains.torque.ki = -1.0,
                ParamError::Negative {
                    field: "gains.torque.ki",
                },
            ),
            (|p| p.ts = 0.0, ParamError::NotPositive { field: "ts" }),
            (
                |p| p.reference.omega_f = 4000.0,
                ParamError::AboveNyquist {
                    field: "reference.omega_f",
                },
            ),
        ];
        for (mutate, want) in cases {
            let mut p = base;
            mutate(&mut p);
            assert_eq!(p.validate(), Err(want));
        }
    }
}
