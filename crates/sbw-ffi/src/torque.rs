//! Torque control: the C ABI of sbw-core's `TorqueControl`, the torque controller (13), Fig. 3(b): `M_mot = (K_p,M + K_i,M/s)(M_tb,ref − M_tb)` with `M_tb,ref = G_ref⁻¹F θ_mot` (9).
//!
//! One period of `step`: `M_tb,ref` from `G_ref⁻¹F` (8), the PI law (13) on `M_tb,ref − M_tb` (or on `M_tb,ref − H M_tb` with the optional feedback filter), saturation and anti-windup.
//! Storage: an `SbwTorqueF32` (`SBW_TORQUE_F32_SIZE` bytes, aligned to
//! `SBW_STORAGE_ALIGN`) the caller owns.

use core::mem::align_of;

use sbw_core::control::TorqueControl;

use crate::fault::SbwFault;
use crate::law;
use crate::params::{SbwLimits, SbwParams};
use crate::status::{SbwField, SbwStatus};
use crate::storage::{fits, Tag, SBW_STORAGE_ALIGN};

/// Bytes of an `SbwTorqueF32` block: at least the size of the controller on every
/// supported target (checked at compile time).
pub const SBW_TORQUE_F32_SIZE: usize = 224;

const _: () = assert!(fits::<TorqueControl<f32>>(SBW_TORQUE_F32_SIZE));
const _: () = assert!(align_of::<SbwTorqueF32>() == SBW_STORAGE_ALIGN);

/// Caller-provided storage of one torque controller (f32). Declare it
/// (static, stack, pool), pass it to `sbw_torque_f32_init`, never touch its bytes.
#[repr(C, align(8))]
pub struct SbwTorqueF32 {
    _opaque: [u8; SBW_TORQUE_F32_SIZE],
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
pub unsafe extern "C" fn sbw_torque_f32_init(
    storage: *mut SbwTorqueF32,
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
            Tag::TorqueF32,
            params,
            limits,
            field,
            TorqueControl::<f32>::try_new,
        )
    }
}

/// One control period: motor angle `theta_mot` \[rad\] and torsion-bar
/// torque `m_tb` \[Nm\] in, the saturated motor torque command
/// `*m_mot` \[Nm\] out (positive resists a positive wheel motion, eq. (2)).
/// Allocation-free, panic-free, O(1). A non-finite or implausible sample
/// latches a fault and the command ramps to 0 (`sbw_torque_f32_fault`).
///
/// Errors: `SBW_STATUS_NULL_POINTER`, `_MISALIGNED`, `_NOT_INITIALISED`
/// (nothing is stepped).
///
/// # Safety
/// `c` is NULL or points to an `SbwTorqueF32`; `m_mot` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn sbw_torque_f32_step(
    c: *mut SbwTorqueF32,
    theta_mot: f32,
    m_tb: f32,
    m_mot: *mut f32,
) -> SbwStatus {
    // SAFETY: forwarded caller contract.
    unsafe {
        law::step::<f32, TorqueControl<f32>>(c.cast(), Tag::TorqueF32, theta_mot, m_tb, m_mot)
    }
}

/// Back to the state right after `sbw_torque_f32_init`; clears a latched fault.
///
/// # Safety
/// `c` is NULL or points to an `SbwTorqueF32`.
#[no_mangle]
pub unsafe extern "C" fn sbw_torque_f32_reset(c: *mut SbwTorqueF32) -> SbwStatus {
    // SAFETY: forwarded caller contract.
    unsafe { law::reset::<f32, TorqueControl<f32>>(c.cast(), Tag::TorqueF32) }
}

/// The latched fault into `*fault` (`SBW_SIGNAL_NONE` when none).
///
/// # Safety
/// `c` is NULL or points to an `SbwTorqueF32`; `fault` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn sbw_torque_f32_fault(
    c: *const SbwTorqueF32,
    fault: *mut SbwFault,
) -> SbwStatus {
    // SAFETY: forwarded caller contract.
    unsafe { law::fault::<f32, TorqueControl<f32>>(c.cast(), Tag::TorqueF32, fault) }
}

/// Bytes of an `SbwTorqueF64` block: at least the size of the controller on every
/// supported target (checked at compile time).
#[cfg(feature = "f64")]
pub const SBW_TORQUE_F64_SIZE: usize = 448;

#[cfg(feature = "f64")]
const _: () = assert!(fits::<TorqueControl<f64>>(SBW_TORQUE_F64_SIZE));
#[cfg(feature = "f64")]
const _: () = assert!(align_of::<SbwTorqueF64>() == SBW_STORAGE_ALIGN);

/// Caller-provided storage of one torque controller (f64). Declare it
/// (static, stack, pool), pass it to `sbw_torque_f64_init`, never touch its bytes.
#[cfg(feature = "f64")]
#[repr(C, align(8))]
pub struct SbwTorqueF64 {
    _opaque: [u8; SBW_TORQUE_F64_SIZE],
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
pub unsafe extern "C" fn sbw_torque_f64_init(
    storage: *mut SbwTorqueF64,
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
            Tag::TorqueF64,
            params,
            limits,
            field,
            TorqueControl::<f64>::try_new,
        )
    }
}

/// One control period: motor angle `theta_mot` \[rad\] and torsion-bar
/// torque `m_tb` \[Nm\] in, the saturated motor torque command
/// `*m_mot` \[Nm\] out (positive resists a positive wheel motion, eq. (2)).
/// Allocation-free, panic-free, O(1). A non-finite or implausible sample
/// latches a fault and the command ramps to 0 (`sbw_torque_f64_fault`).
///
/// Errors: `SBW_STATUS_NULL_POINTER`, `_MISALIGNED`, `_NOT_INITIALISED`
/// (nothing is stepped).
///
/// # Safety
/// `c` is NULL or points to an `SbwTorqueF64`; `m_mot` NULL or writable.
#[cfg(feature = "f64")]
#[no_mangle]
pub unsafe extern "C" fn sbw_torque_f64_step(
    c: *mut SbwTorqueF64,
    theta_mot: f64,
    m_tb: f64,
    m_mot: *mut f64,
) -> SbwStatus {
    // SAFETY: forwarded caller contract.
    unsafe {
        law::step::<f64, TorqueControl<f64>>(c.cast(), Tag::TorqueF64, theta_mot, m_tb, m_mot)
    }
}

/// Back to the state right after `sbw_torque_f64_init`; clears a latched fault.
///
/// # Safety
/// `c` is NULL or points to an `SbwTorqueF64`.
#[cfg(feature = "f64")]
#[no_mangle]
pub unsafe extern "C" fn sbw_torque_f64_reset(c: *mut SbwTorqueF64) -> SbwStatus {
    // SAFETY: forwarded caller contract.
    unsafe { law::reset::<f64, TorqueControl<f64>>(c.cast(), Tag::TorqueF64) }
}

/// The latched fault into `*fault` (`SBW_SIGNAL_NONE` when none).
///
/// # Safety
/// `c` is NULL or points to an `SbwTorqueF64`; `fault` NULL or writable.
#[cfg(feature = "f64")]
#[no_mangle]
pub unsafe extern "C" fn sbw_torque_f64_fault(
    c: *const SbwTorqueF64,
    fault: *mut SbwFault,
) -> SbwStatus {
    // SAFETY: forwarded caller contract.
    unsafe { law::fault::<f64, TorqueControl<f64>>(c.cast(), Tag::TorqueF64, fault) }
}
