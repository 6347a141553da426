//! The parameter set as C structs ([`SbwParams`], [`SbwLimits`]), the
//! presets, and their validation (sbw-core's `Params::validate`,
//! `Limits::validate`).
//!
//! The structs are flat copies of sbw-core's `Params` and `Limits` in the
//! same SI units and `f64` design precision; `Option`s become a kind code
//! (`filter_kind`) or the value 0 (`quantum`, `rate_max`), and enums are
//! `uint32_t` so that an out-of-range value from C is an error code, not
//! undefined behaviour.

use sbw_core::control::Limits;
use sbw_core::params::{
    ArmParams, FeedbackFilter, Gains, Params, PlantParams, PositionGains, ReferenceParams,
    TorqueGains,
};

use crate::status::{from_control, report, Error, SbwField, SbwStatus};

/// `filter_kind` of [`SbwParams`]: no filter, the paper's PI (13) on
/// `M_tb,ref − M_tb`.
pub const SBW_FILTER_NONE: u32 = 0;
/// `filter_kind`: low-pass `H = ω²/(s² + 2ζω s + ω²)` on M_tb (beyond the
/// paper).
pub const SBW_FILTER_LOWPASS: u32 = 1;
/// `filter_kind`: notch `H = (s² + 2ζ_z ω s + ω²)/(s² + 2ζ_p ω s + ω²)`.
pub const SBW_FILTER_NOTCH: u32 = 2;

/// Everything a controller design needs (sbw-core `Params`), SI units.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SbwParams {
    /// Steering-wheel inertia J_s \[kg m²\], > 0 (1).
    pub j_s: f64,
    /// Steering viscous damping b_s \[Nms/rad\], ≥ 0 (1).
    pub b_s: f64,
    /// Torsion-bar stiffness c_tb \[Nm/rad\], > 0 (3).
    pub c_tb: f64,
    /// Torsion-bar damping k_tb \[Nms/rad\], ≥ 0 (3).
    pub k_tb: f64,
    /// Feedback-motor inertia J_mot \[kg m²\], > 0 (2).
    pub j_mot: f64,
    /// Feedback-motor viscous damping b_mot \[Nms/rad\], ≥ 0 (2).
    pub b_mot: f64,
    /// Arm inertia J_arm \[kg m²\], ≥ 0 (4).
    pub j_arm: f64,
    /// Muscle stiffness c_arm \[Nm/rad\], ≥ 0 (4).
    pub c_arm: f64,
    /// Muscle damping k_arm \[Nms/rad\], ≥ 0 (4).
    pub k_arm: f64,
    /// Numerator `[b2, b1, b0]` of `G_ref` (7), highest power first.
    pub ref_num: [f64; 3],
    /// Denominator `[a4, a3, a2, a1, a0]` of `G_ref` (7), highest power
    /// first; Hurwitz.
    pub ref_den: [f64; 5],
    /// ω_f of the filter `F` of (8) \[rad/s\], > 0, below π/T_s.
    pub ref_omega_f: f64,
    /// D_f of `F` (8), > 0.
    pub ref_d_f: f64,
    /// K_p,M of the torque PI (13) \[-\], ≥ 0.
    pub torque_kp: f64,
    /// K_i,M of (13) \[1/s\], ≥ 0.
    pub torque_ki: f64,
    /// `SBW_FILTER_NONE`, `SBW_FILTER_LOWPASS` or `SBW_FILTER_NOTCH`.
    pub filter_kind: u32,
    /// Filter ω \[rad/s\] (low-pass corner or notch frequency).
    pub filter_omega: f64,
    /// Low-pass damping ζ (unused by the notch).
    pub filter_zeta: f64,
    /// Notch numerator damping ζ_z (unused by the low-pass).
    pub filter_zeta_z: f64,
    /// Notch denominator damping ζ_p (unused by the low-pass).
    pub filter_zeta_p: f64,
    /// K_p,θ of the position law (29) \[Nm/rad\], ≥ 0.
    pub position_kp: f64,
    /// K_d,θ of (29) \[Nms/rad\], ≥ 0.
    pub position_kd: f64,
    /// K_i,θ of (29) \[Nm/(rad s)\], ≥ 0.
    pub position_ki: f64,
    /// K_d2,θ of (29) \[Nms²/rad\], ≥ 0.
    pub position_kd2: f64,
    /// Controller period T_s \[s\], > 0.
    pub ts: f64,
}

/// Output limits and plausibility ranges (sbw-core `Limits`), SI units.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SbwLimits {
    /// Command saturation ±m_max \[Nm\], > 0.
    pub m_max: f64,
    /// Command quantum \[Nm\]; 0 for none, else > 0 and ≤ m_max.
    pub quantum: f64,
    /// Command rate limit \[Nm/s\]; 0 for none, else > 0.
    pub rate_max: f64,
    /// Plausibility range |θ_mot| ≤ theta_max \[rad\], > 0.
    pub theta_max: f64,
    /// Plausibility range |M_tb| ≤ m_tb_max \[Nm\], > 0.
    pub m_tb_max: f64,
    /// Slope of the ramp to zero after a fault \[Nm/s\], > 0.
    pub fault_slope: f64,
    /// Decay time constant of a bumpless-transfer offset \[s\], > 0.
    pub transfer_tau: f64,
}

impl From<&Params> for SbwParams {
    fn from(p: &Params) -> Self {
        let (filter_kind, filter_omega, filter_zeta, filter_zeta_z, filter_zeta_p) =
            match p.gains.torque.filter {
                None => (SBW_FILTER_NONE, 0.0, 0.0, 0.0, 0.0),
                Some(FeedbackFilter::LowPass { omega, zeta }) => {
                    (SBW_FILTER_LOWPASS, omega, zeta, 0.0, 0.0)
                }
                Some(FeedbackFilter::Notch {
                    omega,
                    zeta_z,
                    zeta_p,
                }) => (SBW_FILTER_NOTCH, omega, 0.0, zeta_z, zeta_p),
            };
        SbwParams {
            j_s: p.plant.j_s,
            b_s: p.plant.b_s,
            c_tb: p.plant.c_tb,
            k_tb: p.plant.k_tb,
            j_mot: p.plant.j_mot,
            b_mot: p.plant.b_mot,
            j_arm: p.arm.j_arm,
            c_arm: p.arm.c_arm,
            k_arm: p.arm.k_arm,
            ref_num: p.reference.num,
            ref_den: p.reference.den,
            ref_omega_f: p.reference.omega_f,
            ref_d_f: p.reference.d_f,
            torque_kp: p.gains.torque.kp,
            torque_ki: p.gains.torque.ki,
            filter_kind,
            filter_omega,
            filter_zeta,
            filter_zeta_z,
            filter_zeta_p,
            position_kp: p.gains.position.kp,
            position_kd: p.gains.position.kd,
            position_ki: p.gains.position.ki,
            position_kd2: p.gains.position.kd2,
            ts: p.ts,
        }
    }
}

impl SbwParams {
    /// sbw-core's `Params` (not validated yet; an unknown `filter_kind` is
    /// the only error here).
    pub fn to_core(&self) -> Result<Params, Error> {
        let filter = match self.filter_kind {
            SBW_FILTER_NONE => None,
            SBW_FILTER_LOWPASS => Some(FeedbackFilter::LowPass {
                omega: self.filter_omega,
                zeta: self.filter_zeta,
            }),
            SBW_FILTER_NOTCH => Some(FeedbackFilter::Notch {
                omega: self.filter_omega,
                zeta_z: self.filter_zeta_z,
                zeta_p: self.filter_zeta_p,
            }),
            _ => return Err((SbwStatus::BadEnum, SbwField::TorqueFilterKind)),
        };
        Ok(Params {
            plant: PlantParams {
                j_s: self.j_s,
                b_s: self.b_s,
                c_tb: self.c_tb,
                k_tb: self.k_tb,
                j_mot: self.j_mot,
                b_mot: self.b_mot,
            },
            arm: ArmParams {
                j_arm: self.j_arm,
                c_arm: self.c_arm,
                k_arm: self.k_arm,
            },
            reference: ReferenceParams {
                num: self.ref_num,
                den: self.ref_den,
                omega_f: self.ref_omega_f,
                d_f: self.ref_d_f,
            },
            gains: Gains {
                torque: TorqueGains {
                    kp: self.torque_kp,
                    ki: self.torque_ki,
                    filter,
                },
                position: PositionGains {
                    kp: self.position_kp,
                    kd: self.position_kd,
                    ki: self.position_ki,
                    kd2: self.position_kd2,
                },
            },
            ts: self.ts,
        })
    }
}

impl From<&Limits> for SbwLimits {
    fn from(l: &Limits) -> Self {
        SbwLimits {
            m_max: l.m_max,
            quantum: l.quantum.unwrap_or(0.0),
            rate_max: l.rate_max.unwrap_or(0.0),
            theta_max: l.theta_max,
            m_tb_max: l.m_tb_max,
            fault_slope: l.fault_slope,
            transfer_tau: l.transfer_tau,
        }
    }
}

impl SbwLimits {
    /// sbw-core's `Limits`: 0 is "none" for `quantum` and `rate_max`
    /// (anything else, NaN and negatives included, is passed on and
    /// validated).
    #[must_use]
    pub fn to_core(&self) -> Limits {
        let opt = |v: f64| if v == 0.0 { None } else { Some(v) };
        Limits {
            m_max: self.m_max,
            quantum: opt(self.quantum),
            rate_max: opt(self.rate_max),
            theta_max: self.theta_max,
            m_tb_max: self.m_tb_max,
            fault_slope: self.fault_slope,
            transfer_tau: self.transfer_tau,
        }
    }
}

/// Read and validate both structs: sbw-core's `Params` and `Limits`.
///
/// # Safety
/// Each pointer is NULL or points to a readable struct of its type.
pub(crate) unsafe fn read(
    p: *const SbwParams,
    l: *const SbwLimits,
) -> Result<(Params, Limits), Error> {
    let none = (SbwStatus::NullPointer, SbwField::None);
    // SAFETY: the caller's contract; `as_ref` maps NULL to `None`.
    let (p, l) = unsafe { (p.as_ref().ok_or(none)?, l.as_ref().ok_or(none)?) };
    let p = p.to_core()?;
    let l = l.to_core();
    p.validate().map_err(|e| from_control(e.into()))?;
    l.validate().map_err(from_control)?;
    Ok((p, l))
}

/// Write `v` through `out`, or `SBW_STATUS_NULL_POINTER`.
fn put<T>(out: *mut T, v: T) -> SbwStatus {
    if out.is_null() {
        return SbwStatus::NullPointer;
    }
    if !out.is_aligned() {
        return SbwStatus::Misaligned;
    }
    // SAFETY: non-null and aligned; the caller owns the struct it points to.
    unsafe { out.write(v) };
    SbwStatus::Ok
}

/// The robust rig preset (sbw-core `Params::rig`): the one for hardware,
/// stable with margins at one sample of command delay.
#[no_mangle]
pub extern "C" fn sbw_params_rig(out: *mut SbwParams) -> SbwStatus {
    put(out, SbwParams::from(&Params::rig()))
}

/// SPEC §7's starting point (sbw-core `Params::start`): `K_p,M = 1`,
/// `K_i,M = 110`, `K_p,θ = 30`, `K_d,θ = 2`, T_s = 1 ms.
#[no_mangle]
pub extern "C" fn sbw_params_start(out: *mut SbwParams) -> SbwStatus {
    put(out, SbwParams::from(&Params::start()))
}

/// The calibrated reproduction of the paper's figures (sbw-core
/// `Params::chugh2018`); **not for a rig** (unstable with one sample of
/// delay).
#[no_mangle]
pub extern "C" fn sbw_params_chugh2018(out: *mut SbwParams) -> SbwStatus {
    put(out, SbwParams::from(&Params::chugh2018()))
}

/// The default limits: ±7.5 Nm, no quantum, no rate limit, |θ_mot| ≤ 8π
/// rad, |M_tb| ≤ 30 Nm, fault ramp 100 Nm/s, transfer τ = 50 ms.
#[no_mangle]
pub extern "C" fn sbw_limits_default(out: *mut SbwLimits) -> SbwStatus {
    put(out, SbwLimits::from(&Limits::default()))
}

/// Validate a parameter set and limits once, outside the loop (every
/// `*_init` does the same). On error the code says what is wrong and
/// `*field` (if `field` is not NULL) which parameter.
///
/// # Safety
/// `params` and `limits` are NULL or point to readable structs; `field` is
/// NULL or points to a writable `SbwField`.
#[no_mangle]
pub unsafe extern "C" fn sbw_validate(
    params: *const SbwParams,
    limits: *const SbwLimits,
    field: *mut SbwField,
) -> SbwStatus {
    // SAFETY: forwarded caller contract.
    match unsafe { read(params, limits) } {
        Ok(_) => report((SbwStatus::Ok, SbwField::None), field),
        Err(e) => report(e, field),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_round_trip() {
        for p in [Params::start(), Params::chugh2018(), Params::rig()] {
            assert_eq!(SbwParams::from(&p).to_core(), Ok(p));
        }
        let l = Limits {
            quantum: Some(0.03),
            ..Limits::default()
        };
        assert_eq!(SbwLimits::from(&l).to_core(), l);
    }
}
