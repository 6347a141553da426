//! The error codes of every function ([`SbwStatus`]) and the parameter
//! they name ([`SbwField`]): sbw-core's [`ControlError`] flattened into two
//! `#[repr(C)]` enums, since a C caller can hold neither a Rust enum with
//! data nor a `&'static str`.

use sbw_core::control::ControlError;
use sbw_core::filter::FilterError;
use sbw_core::params::ParamError;
use sbw_core::reference::ReferenceError;

/// What a call did (a `uint32_t` in C, whatever the compiler's enum size).
/// `SBW_STATUS_OK` is 0. Every other value but `SBW_STATUS_FAULT_LATCHED`
/// is an error, and the call changed nothing the caller can see (an `init`
/// that fails leaves the storage marked uninitialised);
/// `SBW_STATUS_FAULT_LATCHED` reports a fault (see the function).
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SbwStatus {
    /// Success.
    Ok = 0,
    /// A pointer argument is NULL.
    NullPointer = 1,
    /// The storage is not aligned to `SBW_STORAGE_ALIGN`.
    Misaligned = 2,
    /// The storage size passed is below the object's size (`SBW_*_SIZE`).
    StorageTooSmall = 3,
    /// The storage was never initialised by the matching `*_init` (or is of
    /// another controller type, or its `*_init` failed).
    NotInitialised = 4,
    /// An enum value passed as an integer is out of range (controller kind,
    /// feedback-filter kind).
    BadEnum = 5,
    /// A parameter is NaN or ±∞.
    NotFinite = 6,
    /// A parameter must be > 0 (an inertia, a stiffness, a period).
    NotPositive = 7,
    /// A parameter must be ≥ 0 (a damping, a gain).
    Negative = 8,
    /// The reference denominator of `G_ref` (7) is not Hurwitz.
    NotHurwitz = 9,
    /// The reference numerator has a zero with Re ≥ 0: `G_ref⁻¹F` (8) would
    /// be unstable.
    NotMinimumPhase = 10,
    /// A frequency at or above the Nyquist frequency π/T_s.
    AboveNyquist = 11,
    /// A limit (or the period) must be finite and > 0.
    BadLimit = 12,
    /// The command quantum exceeds `m_max`.
    QuantumAboveLimit = 13,
    /// A limit-cycle monitor setting is out of its range.
    BadSafety = 14,
    /// The reference denominator could not be factored into two sections.
    ReferenceNotFactored = 15,
    /// A discrete filter section could not be designed (unstable or
    /// degenerate after the bilinear transform).
    FilterDesign = 16,
    /// A fault is latched (the switch was refused or the incoming
    /// controller latched one); query it with `*_fault`.
    FaultLatched = 17,
}

/// The parameter an error names: the TOML / Python key of sbw-core
/// (`sbw_field_name` returns it as a C string).
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SbwField {
    /// No field (success, or an error about a pointer or the storage).
    None = 0,
    /// `j_s`, steering-wheel inertia \[kg m²\] (1).
    JS,
    /// `b_s`, steering damping \[Nms/rad\] (1).
    BS,
    /// `c_tb`, torsion-bar stiffness \[Nm/rad\] (3).
    CTb,
    /// `k_tb`, torsion-bar damping \[Nms/rad\] (3).
    KTb,
    /// `j_mot`, motor inertia \[kg m²\] (2).
    JMot,
    /// `b_mot`, motor damping \[Nms/rad\] (2).
    BMot,
    /// `j_arm`, arm inertia \[kg m²\] (4).
    JArm,
    /// `c_arm`, arm stiffness \[Nm/rad\] (4).
    CArm,
    /// `k_arm`, arm damping \[Nms/rad\] (4).
    KArm,
    /// `reference.num` of `G_ref` (7).
    ReferenceNum,
    /// `reference.den` of `G_ref` (7).
    ReferenceDen,
    /// `reference.omega_f` of `F` (8) \[rad/s\].
    ReferenceOmegaF,
    /// `reference.d_f` of `F` (8).
    ReferenceDF,
    /// The reference as a whole (a section that could not be realised).
    Reference,
    /// `gains.torque.kp`, K_p,M (13).
    TorqueKp,
    /// `gains.torque.ki`, K_i,M (13) \[1/s\].
    TorqueKi,
    /// `gains.torque.filter.kind` (`filter_kind` of `SbwParams`).
    TorqueFilterKind,
    /// `gains.torque.filter.omega` \[rad/s\].
    TorqueFilterOmega,
    /// `gains.torque.filter.zeta`.
    TorqueFilterZeta,
    /// `gains.torque.filter.zeta_z`.
    TorqueFilterZetaZ,
    /// `gains.torque.filter.zeta_p`.
    TorqueFilterZetaP,
    /// The torque controller's feedback filter as a whole.
    TorqueFilter,
    /// `gains.position.kp`, K_p,θ (29) \[Nm/rad\].
    PositionKp,
    /// `gains.position.kd`, K_d,θ (29) \[Nms/rad\].
    PositionKd,
    /// `gains.position.ki`, K_i,θ (29) \[Nm/(rad s)\].
    PositionKi,
    /// `gains.position.kd2`, K_d2,θ (29) \[Nms²/rad\].
    PositionKd2,
    /// `ts`, the period T_s \[s\].
    Ts,
    /// `m_max`, the command limit \[Nm\].
    MMax,
    /// `quantum`, the command quantum \[Nm\].
    Quantum,
    /// `rate_max`, the command rate limit \[Nm/s\].
    RateMax,
    /// `theta_max`, the plausibility range of θ_mot \[rad\].
    ThetaMax,
    /// `m_tb_max`, the plausibility range of M_tb \[Nm\].
    MTbMax,
    /// `fault_slope`, the fault ramp \[Nm/s\].
    FaultSlope,
    /// `transfer_tau`, the bumpless-transfer time constant \[s\].
    TransferTau,
    /// `limit_cycle.corner_hz` \[Hz\].
    LimitCycleCornerHz,
    /// `limit_cycle.tau` \[s\].
    LimitCycleTau,
    /// `limit_cycle.command_rms` \[Nm\].
    LimitCycleCommandRms,
    /// `limit_cycle.m_tb_rms` \[Nm\].
    LimitCycleMTbRms,
    /// `limit_cycle.hold` \[s\].
    LimitCycleHold,
    /// `kind`, a controller kind (`SbwKind` value).
    Kind,
    /// A field sbw-core named that this version of the C ABI does not know.
    Other,
}

/// Every field with its sbw-core key, in [`SbwField`] order (one table for
/// both directions, so the two cannot drift apart).
const FIELDS: [(SbwField, &str); 41] = [
    (SbwField::None, ""),
    (SbwField::JS, "j_s"),
    (SbwField::BS, "b_s"),
    (SbwField::CTb, "c_tb"),
    (SbwField::KTb, "k_tb"),
    (SbwField::JMot, "j_mot"),
    (SbwField::BMot, "b_mot"),
    (SbwField::JArm, "j_arm"),
    (SbwField::CArm, "c_arm"),
    (SbwField::KArm, "k_arm"),
    (SbwField::ReferenceNum, "reference.num"),
    (SbwField::ReferenceDen, "reference.den"),
    (SbwField::ReferenceOmegaF, "reference.omega_f"),
    (SbwField::ReferenceDF, "reference.d_f"),
    (SbwField::Reference, "reference"),
    (SbwField::TorqueKp, "gains.torque.kp"),
    (SbwField::TorqueKi, "gains.torque.ki"),
    (SbwField::TorqueFilterKind, "gains.torque.filter.kind"),
    (SbwField::TorqueFilterOmega, "gains.torque.filter.omega"),
    (SbwField::TorqueFilterZeta, "gains.torque.filter.zeta"),
    (SbwField::TorqueFilterZetaZ, "gains.torque.filter.zeta_z"),
    (SbwField::TorqueFilterZetaP, "gains.torque.filter.zeta_p"),
    (SbwField::TorqueFilter, "gains.torque.filter"),
    (SbwField::PositionKp, "gains.position.kp"),
    (SbwField::PositionKd, "gains.position.kd"),
    (SbwField::PositionKi, "gains.position.ki"),
    (SbwField::PositionKd2, "gains.position.kd2"),
    (SbwField::Ts, "ts"),
    (SbwField::MMax, "m_max"),
    (SbwField::Quantum, "quantum"),
    (SbwField::RateMax, "rate_max"),
    (SbwField::ThetaMax, "theta_max"),
    (SbwField::MTbMax, "m_tb_max"),
    (SbwField::FaultSlope, "fault_slope"),
    (SbwField::TransferTau, "transfer_tau"),
    (SbwField::LimitCycleCornerHz, "limit_cycle.corner_hz"),
    (SbwField::LimitCycleTau, "limit_cycle.tau"),
    (SbwField::LimitCycleCommandRms, "limit_cycle.command_rms"),
    (SbwField::LimitCycleMTbRms, "limit_cycle.m_tb_rms"),
    (SbwField::LimitCycleHold, "limit_cycle.hold"),
    (SbwField::Kind, "kind"),
];

/// NUL-terminated copies of the keys for C (`FIELDS` order, then `Other`).
const FIELD_NAMES_C: [&core::ffi::CStr; 42] = [
    c"",
    c"j_s",
    c"b_s",
    c"c_tb",
    c"k_tb",
    c"j_mot",
    c"b_mot",
    c"j_arm",
    c"c_arm",
    c"k_arm",
    c"reference.num",
    c"reference.den",
    c"reference.omega_f",
    c"reference.d_f",
    c"reference",
    c"gains.torque.kp",
    c"gains.torque.ki",
    c"gains.torque.filter.kind",
    c"gains.torque.filter.omega",
    c"gains.torque.filter.zeta",
    c"gains.torque.filter.zeta_z",
    c"gains.torque.filter.zeta_p",
    c"gains.torque.filter",
    c"gains.position.kp",
    c"gains.position.kd",
    c"gains.position.ki",
    c"gains.position.kd2",
    c"ts",
    c"m_max",
    c"quantum",
    c"rate_max",
    c"theta_max",
    c"m_tb_max",
    c"fault_slope",
    c"transfer_tau",
    c"limit_cycle.corner_hz",
    c"limit_cycle.tau",
    c"limit_cycle.command_rms",
    c"limit_cycle.m_tb_rms",
    c"limit_cycle.hold",
    c"kind",
    c"?",
];

impl SbwField {
    /// The field sbw-core names by `key` (`Other` for an unknown key).
    #[must_use]
    pub fn from_key(key: &str) -> Self {
        FIELDS
            .iter()
            .find(|(_, k)| *k == key)
            .map_or(SbwField::Other, |(f, _)| *f)
    }

    /// The sbw-core key (`"?"` for `Other`).
    #[must_use]
    pub fn key(self) -> &'static str {
        FIELDS.get(self as usize).map_or("?", |(_, k)| k)
    }
}

/// An error code and the field it names.
pub type Error = (SbwStatus, SbwField);

fn from_param(e: ParamError) -> Error {
    let status = match e {
        ParamError::NonFinite { .. } => SbwStatus::NotFinite,
        ParamError::NotPositive { .. } => SbwStatus::NotPositive,
        ParamError::Negative { .. } => SbwStatus::Negative,
        ParamError::NotHurwitz { .. } => SbwStatus::NotHurwitz,
        ParamError::NotMinimumPhase { .. } => SbwStatus::NotMinimumPhase,
        ParamError::AboveNyquist { .. } => SbwStatus::AboveNyquist,
    };
    (status, SbwField::from_key(e.field()))
}

fn from_filter(_: FilterError, field: SbwField) -> Error {
    (SbwStatus::FilterDesign, field)
}

/// sbw-core's construction error as a code and a field.
#[must_use]
pub fn from_control(e: ControlError) -> Error {
    match e {
        ControlError::Param(p) | ControlError::Reference(ReferenceError::Param(p)) => from_param(p),
        ControlError::Reference(ReferenceError::Factor(_)) => {
            (SbwStatus::ReferenceNotFactored, SbwField::ReferenceDen)
        }
        ControlError::Reference(ReferenceError::Filter(f)) => from_filter(f, SbwField::Reference),
        ControlError::Filter(f) => from_filter(f, SbwField::TorqueFilter),
        ControlError::BadLimit { field } => (SbwStatus::BadLimit, SbwField::from_key(field)),
        ControlError::QuantumAboveLimit => (SbwStatus::QuantumAboveLimit, SbwField::Quantum),
        ControlError::BadSafety { field, .. } => (SbwStatus::BadSafety, SbwField::from_key(field)),
    }
}

/// Store `field` through `out` when the caller asked for it, return `status`.
pub(crate) fn report(err: Error, out: *mut SbwField) -> SbwStatus {
    if !out.is_null() && out.is_aligned() {
        // SAFETY: non-null and aligned; the caller passes either NULL or a
        // pointer to an `SbwField` it owns (the header's contract).
        unsafe { out.write(err.1) };
    }
    err.0
}

/// The sbw-core key of `field` as a static NUL-terminated string
/// (`"j_mot"`, `"gains.torque.ki"`, …; `""` for `SBW_FIELD_NONE`, `"?"` for
/// an out-of-range value). Never NULL.
#[no_mangle]
pub extern "C" fn sbw_field_name(field: u32) -> *const core::ffi::c_char {
    let i = (field as usize).min(FIELD_NAMES_C.len() - 1);
    FIELD_NAMES_C[i].as_ptr()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_c_cannot_easily_provoke_map_to_their_codes() {
        use sbw_core::poly::FactorError;
        assert_eq!(
            from_control(ControlError::Reference(ReferenceError::Factor(
                FactorError::NoConvergence
            ))),
            (SbwStatus::ReferenceNotFactored, SbwField::ReferenceDen)
        );
        assert_eq!(
            from_control(ControlError::Filter(FilterError::Unstable)),
            (SbwStatus::FilterDesign, SbwField::TorqueFilter)
        );
        assert_eq!(
            from_control(ControlError::Reference(ReferenceError::Filter(
                FilterError::Degenerate
            ))),
            (SbwStatus::FilterDesign, SbwField::Reference)
        );
        assert_eq!(
            from_control(ControlError::Reference(ReferenceError::Param(
                ParamError::NotHurwitz {
                    field: "reference.den"
                }
            ))),
            (SbwStatus::NotHurwitz, SbwField::ReferenceDen)
        );
    }

    #[test]
    fn the_table_is_in_enum_order_and_the_c_names_match() {
        for (i, (f, k)) in FIELDS.iter().enumerate() {
            assert_eq!(*f as usize, i, "{k}");
            assert_eq!(FIELD_NAMES_C[i].to_str().unwrap(), *k);
            assert_eq!(SbwField::from_key(k), *f);
        }
        assert_eq!(SbwField::Other as usize, FIELDS.len());
        assert_eq!(SbwField::from_key("no such key"), SbwField::Other);
    }
}
