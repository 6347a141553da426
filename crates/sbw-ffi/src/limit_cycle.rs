//! The limit-cycle monitor: the C ABI of sbw-core's `LimitCycleMonitor`
//! — a sustained oscillation of `M_mot` or `M_tb` above a corner (default
//! 60 Hz), detected from the energy of a second-order high-pass,
//! averaged with τ, staying above a threshold for `hold` seconds.
//!
//! The caller runs it beside a controller: `observe(command, m_tb)` each
//! period, and on `SBW_STATUS_FAULT_LATCHED` takes the controller to its
//! safe state (sbw-core's `Guarded` does this in Rust).

use core::mem::align_of;

use sbw_core::control::{LimitCycleConfig, LimitCycleMonitor};

use crate::fault::SbwFault;
use crate::status::{from_control, report, SbwField, SbwStatus};
use crate::storage::{fits, get, get_ref, init, put, Tag, SBW_STORAGE_ALIGN};

/// The monitor's settings (sbw-core `LimitCycleConfig`), SI units.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SbwLimitCycleConfig {
    /// Corner of the high-pass \[Hz\], in (0, 0.45/T_s) (default 60).
    pub corner_hz: f64,
    /// Time constant τ of the energy average \[s\], ≥ T_s (default 0.01).
    pub tau: f64,
    /// Threshold of the high-passed command's RMS \[Nm\], > 0 (default 3).
    pub command_rms: f64,
    /// Threshold of the high-passed M_tb's RMS \[Nm\], > 0 (default 4.5).
    pub m_tb_rms: f64,
    /// How long the energy must stay above a threshold \[s\], in [0, 10]
    /// (default 0.03; at least one period).
    pub hold: f64,
}

impl From<&SbwLimitCycleConfig> for LimitCycleConfig {
    fn from(c: &SbwLimitCycleConfig) -> Self {
        LimitCycleConfig {
            corner_hz: c.corner_hz,
            tau: c.tau,
            command_rms: c.command_rms,
            m_tb_rms: c.m_tb_rms,
            hold: c.hold,
        }
    }
}

/// The default settings (60 Hz, 10 ms, 3 Nm, 4.5 Nm, 30 ms).
#[no_mangle]
pub extern "C" fn sbw_limit_cycle_config_default(out: *mut SbwLimitCycleConfig) -> SbwStatus {
    let d = LimitCycleConfig::DEFAULT;
    put(
        out,
        SbwLimitCycleConfig {
            corner_hz: d.corner_hz,
            tau: d.tau,
            command_rms: d.command_rms,
            m_tb_rms: d.m_tb_rms,
            hold: d.hold,
        },
    )
}

/// Bytes of an `SbwLimitCycleF32` block (checked at compile time).
pub const SBW_LIMIT_CYCLE_F32_SIZE: usize = 128;

const _: () = assert!(fits::<LimitCycleMonitor<f32>>(SBW_LIMIT_CYCLE_F32_SIZE));
const _: () = assert!(align_of::<SbwLimitCycleF32>() == SBW_STORAGE_ALIGN);

/// Caller-provided storage of one limit-cycle monitor (f32).
#[repr(C, align(8))]
pub struct SbwLimitCycleF32 {
    _opaque: [u8; SBW_LIMIT_CYCLE_F32_SIZE],
}

/// Validate `config` for the period `ts` \[s\] and place the monitor in
/// `storage`. Errors: the storage errors of `sbw_torque_f32_init`,
/// `SBW_STATUS_BAD_SAFETY` with `*field` naming the setting,
/// `SBW_STATUS_BAD_LIMIT` with `SBW_FIELD_TS` for a bad period.
///
/// # Safety
/// `storage` NULL or `size` writable bytes; `config` NULL or readable;
/// `field` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn sbw_limit_cycle_f32_init(
    storage: *mut SbwLimitCycleF32,
    size: usize,
    config: *const SbwLimitCycleConfig,
    ts: f64,
    field: *mut SbwField,
) -> SbwStatus {
    // SAFETY: forwarded caller contract; `as_ref` maps NULL to `None`.
    let r = unsafe {
        init(storage.cast(), size, Tag::LimitCycleF32, || {
            let c = config
                .as_ref()
                .ok_or((SbwStatus::NullPointer, SbwField::None))?;
            LimitCycleMonitor::<f32>::new(&c.into(), ts).map_err(from_control)
        })
    };
    match r {
        Ok(()) => report((SbwStatus::Ok, SbwField::None), field),
        Err(Ok(s)) => report((s, SbwField::None), field),
        Err(Err(e)) => report(e, field),
    }
}

/// One period: the command `m_mot` output \[Nm\] and the measured
/// torque `m_tb` \[Nm\]. Returns `SBW_STATUS_FAULT_LATCHED` once the
/// oscillation has lasted `hold` (new or old; `sbw_limit_cycle_f32_fault` says which
/// signal), `SBW_STATUS_OK` otherwise. O(1): two biquad sections.
///
/// # Safety
/// `m` NULL or an `SbwLimitCycleF32`.
#[no_mangle]
pub unsafe extern "C" fn sbw_limit_cycle_f32_observe(
    m: *mut SbwLimitCycleF32,
    m_mot: f32,
    m_tb: f32,
) -> SbwStatus {
    // SAFETY: forwarded caller contract.
    match unsafe { get::<LimitCycleMonitor<f32>>(m.cast(), Tag::LimitCycleF32) } {
        Ok(mon) => match mon.observe(m_mot, m_tb) {
            None => SbwStatus::Ok,
            Some(_) => SbwStatus::FaultLatched,
        },
        Err(s) => s,
    }
}

/// Back to rest, fault cleared.
///
/// # Safety
/// `m` NULL or an `SbwLimitCycleF32`.
#[no_mangle]
pub unsafe extern "C" fn sbw_limit_cycle_f32_reset(m: *mut SbwLimitCycleF32) -> SbwStatus {
    // SAFETY: forwarded caller contract.
    match unsafe { get::<LimitCycleMonitor<f32>>(m.cast(), Tag::LimitCycleF32) } {
        Ok(mon) => {
            mon.reset();
            SbwStatus::Ok
        }
        Err(s) => s,
    }
}

/// The latched fault into `*fault` (`SBW_SIGNAL_NONE` when none).
///
/// # Safety
/// `m` NULL or an `SbwLimitCycleF32`; `fault` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn sbw_limit_cycle_f32_fault(
    m: *const SbwLimitCycleF32,
    fault: *mut SbwFault,
) -> SbwStatus {
    // SAFETY: forwarded caller contract.
    match unsafe { get_ref::<LimitCycleMonitor<f32>>(m.cast(), Tag::LimitCycleF32) } {
        Ok(mon) => put(fault, SbwFault::from(mon.fault())),
        Err(s) => s,
    }
}

/// Bytes of an `SbwLimitCycleF64` block (checked at compile time).
#[cfg(feature = "f64")]
pub const SBW_LIMIT_CYCLE_F64_SIZE: usize = 224;

#[cfg(feature = "f64")]
const _: () = assert!(fits::<LimitCycleMonitor<f64>>(SBW_LIMIT_CYCLE_F64_SIZE));
#[cfg(feature = "f64")]
const _: () = assert!(align_of::<SbwLimitCycleF64>() == SBW_STORAGE_ALIGN);

/// Caller-provided storage of one limit-cycle monitor (f64).
#[cfg(feature = "f64")]
#[repr(C, align(8))]
pub struct SbwLimitCycleF64 {
    _opaque: [u8; SBW_LIMIT_CYCLE_F64_SIZE],
}

/// Validate `config` for the period `ts` \[s\] and place the monitor in
/// `storage`. Errors: the storage errors of `sbw_torque_f64_init`,
/// `SBW_STATUS_BAD_SAFETY` with `*field` naming the setting,
/// `SBW_STATUS_BAD_LIMIT` with `SBW_FIELD_TS` for a bad period.
///
/// # Safety
/// `storage` NULL or `size` writable bytes; `config` NULL or readable;
/// `field` NULL or writable.
#[cfg(feature = "f64")]
#[no_mangle]
pub unsafe extern "C" fn sbw_limit_cycle_f64_init(
    storage: *mut SbwLimitCycleF64,
    size: usize,
    config: *const SbwLimitCycleConfig,
    ts: f64,
    field: *mut SbwField,
) -> SbwStatus {
    // SAFETY: forwarded caller contract; `as_ref` maps NULL to `None`.
    let r = unsafe {
        init(storage.cast(), size, Tag::LimitCycleF64, || {
            let c = config
                .as_ref()
                .ok_or((SbwStatus::NullPointer, SbwField::None))?;
            LimitCycleMonitor::<f64>::new(&c.into(), ts).map_err(from_control)
        })
    };
    match r {
        Ok(()) => report((SbwStatus::Ok, SbwField::None), field),
        Err(Ok(s)) => report((s, SbwField::None), field),
        Err(Err(e)) => report(e, field),
    }
}

/// One period: the command `m_mot` output \[Nm\] and the measured
/// torque `m_tb` \[Nm\]. Returns `SBW_STATUS_FAULT_LATCHED` once the
/// oscillation has lasted `hold` (new or old; `sbw_limit_cycle_f64_fault` says which
/// signal), `SBW_STATUS_OK` otherwise. O(1): two biquad sections.
///
/// # Safety
/// `m` NULL or an `SbwLimitCycleF64`.
#[cfg(feature = "f64")]
#[no_mangle]
pub unsafe extern "C" fn sbw_limit_cycle_f64_observe(
    m: *mut SbwLimitCycleF64,
    m_mot: f64,
    m_tb: f64,
) -> SbwStatus {
    // SAFETY: forwarded caller contract.
    match unsafe { get::<LimitCycleMonitor<f64>>(m.cast(), Tag::LimitCycleF64) } {
        Ok(mon) => match mon.observe(m_mot, m_tb) {
            None => SbwStatus::Ok,
            Some(_) => SbwStatus::FaultLatched,
        },
        Err(s) => s,
    }
}

/// Back to rest, fault cleared.
///
/// # Safety
/// `m` NULL or an `SbwLimitCycleF64`.
#[cfg(feature = "f64")]
#[no_mangle]
pub unsafe extern "C" fn sbw_limit_cycle_f64_reset(m: *mut SbwLimitCycleF64) -> SbwStatus {
    // SAFETY: forwarded caller contract.
    match unsafe { get::<LimitCycleMonitor<f64>>(m.cast(), Tag::LimitCycleF64) } {
        Ok(mon) => {
            mon.reset();
            SbwStatus::Ok
        }
        Err(s) => s,
    }
}

/// The latched fault into `*fault` (`SBW_SIGNAL_NONE` when none).
///
/// # Safety
/// `m` NULL or an `SbwLimitCycleF64`; `fault` NULL or writable.
#[cfg(feature = "f64")]
#[no_mangle]
pub unsafe extern "C" fn sbw_limit_cycle_f64_fault(
    m: *const SbwLimitCycleF64,
    fault: *mut SbwFault,
) -> SbwStatus {
    // SAFETY: forwarded caller contract.
    match unsafe { get_ref::<LimitCycleMonitor<f64>>(m.cast(), Tag::LimitCycleF64) } {
        Ok(mon) => put(fault, SbwFault::from(mon.fault())),
        Err(s) => s,
    }
}
