//! Position control: the C ABI of sbw-core's `PositionControl`, the position controller (25), (29), Fig. 3(c): `M_mot = (K_p,θ + K_i,θ/s + F(s)(K_d,θ s + K_d2,θ s²))(θ_mot − θ_mot,ref)` with `θ_mot,ref = G_ref M_tb`.
//!
//! One period of `step`: `θ_mot,ref` from `G_ref` (7) on M_tb, the law (29) on `θ_mot − θ_mot,ref` (the derivative through `F` (8)), saturation and anti-windup.
//! Storage: an `SbwPositionF32` (`SBW_POSITION_F32_SIZE` bytes, aligned to
//! `SBW_STORAGE_ALIGN`) the caller owns.

use core::mem::align_of;

use sbw_core::control::PositionControl;

use crate::fault::SbwFault;
use crate::law;
use crate::params::{SbwLimits, SbwParams};
use crate::status::{SbwField, SbwStatus};
use crate::storage::{fits, Tag, SBW_STORAGE_ALIGN};

/// Bytes of an `SbwPositionF32` block: at least the size of the controller on every
/// supported target (checked at compile time).
pub const SBW_POSITION_F32_SIZE: usize = 224;

const _: () = assert!(fits::<PositionControl<f32>>(SBW_POSITION_F32_SIZE));
const _: () = assert!(align_of::<SbwPositionF32>() == SBW_STORAGE_ALIGN);

/// Caller-provided storage of one position controller (f32). Declare it
/// (static, stack, pool), pass it to `sbw_position_f32_init`, never touch its bytes.
#[repr(C, align(8))]
pub struct SbwPositionF32 {
    _opaque: [u8; SBW_POSITION_F32_SIZE],
}

/// Validate `params` and `limits`, design the controller (f64, rounded
/// once to f32) and place it in `storage` (`size` bytes, normally
/// `sizeof *storage`). Not for the control loop: it factors the reference
/// and designs the filters.
///
/// Errors: `SBW_STATUS_NULL_POINTER`, `_MISALIGNED`, `_STORAGE_TOO_SMALL`,
/// and the parameter errors of `sbw_validate` with `*field` (if `field`
/// is not NULL) naming the parameter. On error the storage is left
/// uninitialised.
///
/// # Safety
/// `storage` is NULL or points to `size` writable bytes; `params`,
/// `limits` NULL or readable; `field` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn sbw_position_f32_init(
    storage: *mut SbwPositionF32,
    size: usize,
    params: *const SbwParams,
    limits: *const SbwLimits,
    field: *mut SbwField,
) -> SbwStatus {
    // SAFETY: forwarded caller contract.
    unsafe {
        law::create(
            storage.cast(),
            size,
            Tag::PositionF32,
            params,
            limits,
            field,
            PositionControl::<f32>::try_new,
        )
    }
}

/// One control period: motor angle `theta_mot` \[rad\] and torsion-bar
/// torque `m_tb` \[Nm\] in, the saturated motor torque command
/// `*m_mot` \[Nm\] out (positive resists a positive wheel motion, eq. (2)).
/// Allocation-free, panic-free, O(1). A non-finite or implausible sample
/// latches a fault and the command ramps to 0 (`sbw_position_f32_fault`).
///
/// Errors: `SBW_STATUS_NULL_POINTER`, `_MISALIGNED`, `_NOT_INITIALISED`
/// (nothing is stepped).
///
/// # Safety
/// `c` is NULL or points to an `SbwPositionF32`; `m_mot` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn sbw_position_f32_step(
    c: *mut SbwPositionF32,
    theta_mot: f32,
    m_tb: f32,
    m_mot: *mut f32,
) -> SbwStatus {
    // SAFETY: forwarded caller contract.
    unsafe {
        law::step::<f32, PositionControl<f32>>(c.cast(), Tag::PositionF32, theta_mot, m_tb, m_mot)
    }
}

/// Back to the state right after `sbw_position_f32_init`; clears a latched fault.
///
/// # Safety
/// `c` is NULL or points to an `SbwPositionF32`.
#[no_mangle]
pub unsafe extern "C" fn sbw_position_f32_reset(c: *mut SbwPositionF32) -> SbwStatus {
    // SAFETY: forwarded caller contract.
    unsafe { law::reset::<f32, PositionControl<f32>>(c.cast(), Tag::PositionF32) }
}

/// The latched fault into `*fault` (`SBW_SIGNAL_NONE` when none).
///
/// # Safety
/// `c` is NULL or points to an `SbwPositionF32`; `fault` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn sbw_position_f32_fault(
    c: *const SbwPositionF32,
    fault: *mut SbwFault,
) -> SbwStatus {
    // SAFETY: forwarded caller contract.
    unsafe { law::fault::<f32, PositionControl<f32>>(c.cast(), Tag::PositionF32, fault) }
}

/// Bytes of an `SbwPositionF64` block: at least the size of the controller on every
/// supported target (checked at compile time).
#[cfg(feature = "f64")]
pub const SBW_POSITION_F64_SIZE: usize = 448;

#[cfg(feature = "f64")]
const _: () = assert!(fits::<PositionControl<f64>>(SBW_POSITION_F64_SIZE));
#[cfg(feature = "f64")]
const _: () = assert!(align_of::<SbwPositionF64>() == SBW_STORAGE_ALIGN);

/// Caller-provided storage of one position controller (f64). Declare it
/// (static, stack, pool), pass it to `sbw_position_f64_init`, never touch its bytes.
#[cfg(feature = "f64")]
#[repr(C, align(8))]
pub struct SbwPositionF64 {
    _opaque: [u8; SBW_POSITION_F64_SIZE],
}

/// Validate `params` and `limits`, design the controller (f64, rounded
/// once to f64) and place it in `storage` (`size` bytes, normally
/// `sizeof *storage`). Not for the control loop: it factors the reference
/// and designs the filters.
///
/// Errors: `SBW_STATUS_NULL_POINTER`, `_MISALIGNED`, `_STORAGE_TOO_SMALL`,
/// and the parameter errors of `sbw_validate` with `*field` (if `field`
/// is not NULL) naming the parameter. On error the storage is left
/// uninitialised.
///
/// # Safety
/// `storage` is NULL or points to `size` writable bytes; `params`,
/// `limits` NULL or readable; `field` NULL or writable.
#[cfg(feature = "f64")]
#[no_mangle]
pub unsafe extern "C" fn sbw_position_f64_init(
    storage: *mut SbwPositionF64,
    size: usize,
    params: *const SbwParams,
    limits: *const SbwLimits,
    field: *mut SbwField,
) -> SbwStatus {
    // SAFETY: forwarded caller contract.
    unsafe {
        law::create(
            storage.cast(),
            size,
            Tag::PositionF64,
            params,
            limits,
            field,
            PositionControl::<f64>::try_new,
        )
    }
}

/// One control period: motor angle `theta_mot` \[rad\] and torsion-bar
/// torque `m_tb` \[Nm\] in, the saturated motor torque command
/// `*m_mot` \[Nm\] out (positive resists a positive wheel motion, eq. (2)).
/// Allocation-free, panic-free, O(1). A non-finite or implausible sample
/// latches a fault and the command ramps to 0 (`sbw_position_f64_fault`).
///
/// Errors: `SBW_STATUS_NULL_POINTER`, `_MISALIGNED`, `_NOT_INITIALISED`
/// (nothing is stepped).
///
/// # Safety
/// `c` is NULL or points to an `SbwPositionF64`; `m_mot` NULL or writable.
#[cfg(feature = "f64")]
#[no_mangle]
pub unsafe extern "C" fn sbw_position_f64_step(
    c: *mut SbwPositionF64,
    theta_mot: f64,
    m_tb: f64,
    m_mot: *mut f64,
) -> SbwStatus {
    // SAFETY: forwarded caller contract.
    unsafe {
        law::step::<f64, PositionControl<f64>>(c.cast(), Tag::PositionF64, theta_mot, m_tb, m_mot)
    }
}

/// Back to the state right after `sbw_position_f64_init`; clears a latched fault.
///
/// # Safety
/// `c` is NULL or points to an `SbwPositionF64`.
#[cfg(feature = "f64")]
#[no_mangle]
pub unsafe extern "C" fn sbw_position_f64_reset(c: *mut SbwPositionF64) -> SbwStatus {
    // SAFETY: forwarded caller contract.
    unsafe { law::reset::<f64, PositionControl<f64>>(c.cast(), Tag::PositionF64) }
}

/// The latched fault into `*fault` (`SBW_SIGNAL_NONE` when none).
///
/// # Safety
/// `c` is NULL or points to an `SbwPositionF64`; `fault` NULL or writable.
#[cfg(feature = "f64")]
#[no_mangle]
pub unsafe extern "C" fn sbw_position_f64_fault(
    c: *const SbwPositionF64,
    fault: *mut SbwFault,
) -> SbwStatus {
    // SAFETY: forwarded caller contract.
    unsafe { law::fault::<f64, PositionControl<f64>>(c.cast(), Tag::PositionF64, fault) }
}
