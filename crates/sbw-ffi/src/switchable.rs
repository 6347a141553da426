//! The switchable controller: the C ABI of sbw-core's `Haptic`, all three
//! laws built once, one active, the other two tracking the measurements so
//! that `switch` is bumpless (the incoming law's filters are already
//! settled, its integrator is loaded with the applied command and the rest
//! becomes a decaying offset, τ = `transfer_tau`).
//!
//! One period of `step`: the active law's step and the two inactive laws'
//! filter tracking — the cost of being ready to switch at any period.

use core::mem::align_of;

use sbw_core::control::{Haptic, Kind, Measurement};

use crate::fault::SbwFault;
use crate::law;
use crate::params::{SbwLimits, SbwParams};
use crate::status::{SbwField, SbwStatus};
use crate::storage::{fits, get, get_ref, put, Tag, SBW_STORAGE_ALIGN};

/// The controller kinds, passed as `uint32_t` (an out-of-range value is
/// `SBW_STATUS_BAD_ENUM`, not undefined behaviour).
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SbwKind {
    /// Open loop (9), Fig. 3(a).
    OpenLoop = 0,
    /// Torque control (13), Fig. 3(b).
    Torque = 1,
    /// Position control (25), (29), Fig. 3(c).
    Position = 2,
}

fn kind(k: u32) -> Result<Kind, SbwStatus> {
    match k {
        0 => Ok(Kind::OpenLoop),
        1 => Ok(Kind::Torque),
        2 => Ok(Kind::Position),
        _ => Err(SbwStatus::BadEnum),
    }
}

fn code(k: Kind) -> u32 {
    match k {
        Kind::OpenLoop => SbwKind::OpenLoop as u32,
        Kind::Torque => SbwKind::Torque as u32,
        Kind::Position => SbwKind::Position as u32,
    }
}

/// Bytes of an `SbwSwitchableF32` block (checked at compile time).
pub const SBW_SWITCHABLE_F32_SIZE: usize = 576;

const _: () = assert!(fits::<Haptic<f32>>(SBW_SWITCHABLE_F32_SIZE));
const _: () = assert!(align_of::<SbwSwitchableF32>() == SBW_STORAGE_ALIGN);

/// Caller-provided storage of one switchable controller (f32).
#[repr(C, align(8))]
pub struct SbwSwitchableF32 {
    _opaque: [u8; SBW_SWITCHABLE_F32_SIZE],
}

/// Validate, design all three laws (f64, rounded once to f32) and place
/// them in `storage`, `initial` (an `SbwKind`) active. Errors as
/// `sbw_torque_f32_init`, and `SBW_STATUS_BAD_ENUM` with `SBW_FIELD_KIND`
/// for an unknown kind.
///
/// # Safety
/// As `sbw_torque_f32_init`.
#[no_mangle]
pub unsafe extern "C" fn sbw_switchable_f32_init(
    storage: *mut SbwSwitchableF32,
    size: usize,
    params: *const SbwParams,
    limits: *const SbwLimits,
    initial: u32,
    field: *mut SbwField,
) -> SbwStatus {
    let Ok(initial) = kind(initial) else {
        return crate::status::report((SbwStatus::BadEnum, SbwField::Kind), field);
    };
    // SAFETY: forwarded caller contract.
    unsafe {
        law::create(
            storage.cast(),
            size,
            Tag::SwitchableF32,
            params,
            limits,
            field,
            |p, l| Haptic::<f32>::try_new(p, l, initial),
        )
    }
}

/// One period of the active law (motor angle `theta_mot` \[rad\] and
/// torsion-bar torque `m_tb` \[Nm\] in, command `*m_mot` \[Nm\] out), the
/// two inactive laws tracking. Errors as `sbw_torque_f32_step`.
///
/// # Safety
/// `c` NULL or an `SbwSwitchableF32`; `m_mot` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn sbw_switchable_f32_step(
    c: *mut SbwSwitchableF32,
    theta_mot: f32,
    m_tb: f32,
    m_mot: *mut f32,
) -> SbwStatus {
    // SAFETY: forwarded caller contract.
    unsafe { law::step::<f32, Haptic<f32>>(c.cast(), Tag::SwitchableF32, theta_mot, m_tb, m_mot) }
}

/// Make `kind` (an `SbwKind`) active, bumplessly, with this period's
/// measurement (`theta_mot` \[rad\], `m_tb` \[Nm\]); then call `step`
/// with the same measurement. Switching to the active kind does nothing.
///
/// Errors: `SBW_STATUS_BAD_ENUM` (unknown kind, nothing changed),
/// `SBW_STATUS_FAULT_LATCHED` (a fault was latched before, so the switch
/// was refused, or the incoming law latched one on this measurement; the
/// command ramps to 0 either way), and the storage errors of `step`.
///
/// # Safety
/// `c` NULL or an `SbwSwitchableF32`.
#[no_mangle]
pub unsafe extern "C" fn sbw_switchable_f32_switch(
    c: *mut SbwSwitchableF32,
    kind: u32,
    theta_mot: f32,
    m_tb: f32,
) -> SbwStatus {
    // SAFETY: forwarded caller contract.
    let h = match unsafe { get::<Haptic<f32>>(c.cast(), Tag::SwitchableF32) } {
        Ok(h) => h,
        Err(s) => return s,
    };
    let k = match self::kind(kind) {
        Ok(k) => k,
        Err(s) => return s,
    };
    match h.switch_to(k, &Measurement::new(theta_mot, m_tb)) {
        Ok(()) => SbwStatus::Ok,
        Err(_) => SbwStatus::FaultLatched,
    }
}

/// The active kind into `*kind` (an `SbwKind` value).
///
/// # Safety
/// `c` NULL or an `SbwSwitchableF32`; `kind` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn sbw_switchable_f32_active(
    c: *const SbwSwitchableF32,
    kind: *mut u32,
) -> SbwStatus {
    // SAFETY: forwarded caller contract.
    match unsafe { get_ref::<Haptic<f32>>(c.cast(), Tag::SwitchableF32) } {
        Ok(h) => put(kind, code(h.active())),
        Err(s) => s,
    }
}

/// All three laws back to their state after init (the active kind is
/// kept); clears a latched fault.
///
/// # Safety
/// `c` NULL or an `SbwSwitchableF32`.
#[no_mangle]
pub unsafe extern "C" fn sbw_switchable_f32_reset(c: *mut SbwSwitchableF32) -> SbwStatus {
    // SAFETY: forwarded caller contract.
    unsafe { law::reset::<f32, Haptic<f32>>(c.cast(), Tag::SwitchableF32) }
}

/// The active law's latched fault into `*fault`.
///
/// # Safety
/// `c` NULL or an `SbwSwitchableF32`; `fault` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn sbw_switchable_f32_fault(
    c: *const SbwSwitchableF32,
    fault: *mut SbwFault,
) -> SbwStatus {
    // SAFETY: forwarded caller contract.
    unsafe { law::fault::<f32, Haptic<f32>>(c.cast(), Tag::SwitchableF32, fault) }
}

/// Bytes of an `SbwSwitchableF64` block (checked at compile time).
#[cfg(feature = "f64")]
pub const SBW_SWITCHABLE_F64_SIZE: usize = 1152;

#[cfg(feature = "f64")]
const _: () = assert!(fits::<Haptic<f64>>(SBW_SWITCHABLE_F64_SIZE));
#[cfg(feature = "f64")]
const _: () = assert!(align_of::<SbwSwitchableF64>() == SBW_STORAGE_ALIGN);

/// Caller-provided storage of one switchable controller (f64).
#[cfg(feature = "f64")]
#[repr(C, align(8))]
pub struct SbwSwitchableF64 {
    _opaque: [u8; SBW_SWITCHABLE_F64_SIZE],
}

/// Validate, design all three laws (f64, rounded once to f64) and place
/// them in `storage`, `initial` (an `SbwKind`) active. Errors as
/// `sbw_torque_f64_init`, and `SBW_STATUS_BAD_ENUM` with `SBW_FIELD_KIND`
/// for an unknown kind.
///
/// # Safety
/// As `sbw_torque_f64_init`.
#[cfg(feature = "f64")]
#[no_mangle]
pub unsafe extern "C" fn sbw_switchable_f64_init(
    storage: *mut SbwSwitchableF64,
    size: usize,
    params: *const SbwParams,
    limits: *const SbwLimits,
    initial: u32,
    field: *mut SbwField,
) -> SbwStatus {
    let Ok(initial) = kind(initial) else {
        return crate::status::report((SbwStatus::BadEnum, SbwField::Kind), field);
    };
    // SAFETY: forwarded caller contract.
    unsafe {
        law::create(
            storage.cast(),
            size,
            Tag::SwitchableF64,
            params,
            limits,
            field,
            |p, l| Haptic::<f64>::try_new(p, l, initial),
        )
    }
}

/// One period of the active law (motor angle `theta_mot` \[rad\] and
/// torsion-bar torque `m_tb` \[Nm\] in, command `*m_mot` \[Nm\] out), the
/// two inactive laws tracking. Errors as `sbw_torque_f64_step`.
///
/// # Safety
/// `c` NULL or an `SbwSwitchableF64`; `m_mot` NULL or writable.
#[cfg(feature = "f64")]
#[no_mangle]
pub unsafe extern "C" fn sbw_switchable_f64_step(
    c: *mut SbwSwitchableF64,
    theta_mot: f64,
    m_tb: f64,
    m_mot: *mut f64,
) -> SbwStatus {
    // SAFETY: forwarded caller contract.
    unsafe { law::step::<f64, Haptic<f64>>(c.cast(), Tag::SwitchableF64, theta_mot, m_tb, m_mot) }
}

/// Make `kind` (an `SbwKind`) active, bumplessly, with this period's
/// measurement (`theta_mot` \[rad\], `m_tb` \[Nm\]); then call `step`
/// with the same measurement. Switching to the active kind does nothing.
///
/// Errors: `SBW_STATUS_BAD_ENUM` (unknown kind, nothing changed),
/// `SBW_STATUS_FAULT_LATCHED` (a fault was latched before, so the switch
/// was refused, or the incoming law latched one on this measurement; the
/// command ramps to 0 either way), and the storage errors of `step`.
///
/// # Safety
/// `c` NULL or an `SbwSwitchableF64`.
#[cfg(feature = "f64")]
#[no_mangle]
pub unsafe extern "C" fn sbw_switchable_f64_switch(
    c: *mut SbwSwitchableF64,
    kind: u32,
    theta_mot: f64,
    m_tb: f64,
) -> SbwStatus {
    // SAFETY: forwarded caller contract.
    let h = match unsafe { get::<Haptic<f64>>(c.cast(), Tag::SwitchableF64) } {
        Ok(h) => h,
        Err(s) => return s,
    };
    let k = match self::kind(kind) {
        Ok(k) => k,
        Err(s) => return s,
    };
    match h.switch_to(k, &Measurement::new(theta_mot, m_tb)) {
        Ok(()) => SbwStatus::Ok,
        Err(_) => SbwStatus::FaultLatched,
    }
}

/// The active kind into `*kind` (an `SbwKind` value).
///
/// # Safety
/// `c` NULL or an `SbwSwitchableF64`; `kind` NULL or writable.
#[cfg(feature = "f64")]
#[no_mangle]
pub unsafe extern "C" fn sbw_switchable_f64_active(
    c: *const SbwSwitchableF64,
    kind: *mut u32,
) -> SbwStatus {
    // SAFETY: forwarded caller contract.
    match unsafe { get_ref::<Haptic<f64>>(c.cast(), Tag::SwitchableF64) } {
        Ok(h) => put(kind, code(h.active())),
        Err(s) => s,
    }
}

/// All three laws back to their state after init (the active kind is
/// kept); clears a latched fault.
///
/// # Safety
/// `c` NULL or an `SbwSwitchableF64`.
#[cfg(feature = "f64")]
#[no_mangle]
pub unsafe extern "C" fn sbw_switchable_f64_reset(c: *mut SbwSwitchableF64) -> SbwStatus {
    // SAFETY: forwarded caller contract.
    unsafe { law::reset::<f64, Haptic<f64>>(c.cast(), Tag::SwitchableF64) }
}

/// The active law's latched fault into `*fault`.
///
/// # Safety
/// `c` NULL or an `SbwSwitchableF64`; `fault` NULL or writable.
#[cfg(feature = "f64")]
#[no_mangle]
pub unsafe extern "C" fn sbw_switchable_f64_fault(
    c: *const SbwSwitchableF64,
    fault: *mut SbwFault,
) -> SbwStatus {
    // SAFETY: forwarded caller contract.
    unsafe { law::fault::<f64, Haptic<f64>>(c.cast(), Tag::SwitchableF64, fault) }
}
