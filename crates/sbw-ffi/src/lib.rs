//! # sbw-ffi
//!
//! The C ABI of [sbw-core](sbw_core): validate a parameter set given as a C
//! struct, build the open-loop (9), torque (13), position (25)/(29) and
//! switchable controllers and the limit-cycle monitor in storage the caller
//! provides, and step them — measurement in, command out. Built as a
//! `staticlib` for `thumbv7em-none-eabihf` (Cortex-M4F; `f32` only) and
//! for the host (`f32` and `f64`); the header `include/sbw.h` is generated
//! by cbindgen (`cbindgen.toml`) and checked up to date by the test
//! command.
//!
//! | module | holds |
//! |---|---|
//! | [`status`] | [`SbwStatus`](status::SbwStatus) error codes, [`SbwField`](status::SbwField) naming the parameter |
//! | [`params`] | [`SbwParams`](params::SbwParams), [`SbwLimits`](params::SbwLimits), presets, `sbw_validate` |
//! | [`storage`] | caller-provided blocks: NULL, alignment, size and type-tag checks |
//! | [`fault`] | [`SbwFault`](fault::SbwFault), the latched fault |
//! | `law` | what the controllers' functions share |
//! | [`open_loop`], [`torque`], [`position`] | one law each |
//! | [`switchable`] | all three, bumpless switching (sbw-core `Haptic`) |
//! | [`limit_cycle`] | the limit-cycle monitor |
//!
//! ## Contract
//!
//! - **No allocation.** Each object lives in an opaque block the caller
//!   declares (`SbwTorqueF32 c;`) with size `SBW_*_SIZE` and alignment
//!   `SBW_STORAGE_ALIGN`, both checked against the Rust types at compile
//!   time and the pointer, alignment and size again at run time.
//! - **No panic crosses the boundary.** Every function returns an
//!   [`SbwStatus`](status::SbwStatus); the per-period functions are
//!   allocation-free, panic-free and O(1), as sbw-core's. The staticlib is
//!   built with `panic = "abort"` (`[profile.ffi]`); without `std` its
//!   panic handler halts the core (none is reachable: the firmware example
//!   checks that no step function reaches a panic entry in its image).
//! - **Design once, step often.** `*_init` validates and designs in `f64`
//!   (the reference factorisation, the bilinear transforms): call it
//!   outside the control loop.
//! - Enum *inputs* are `uint32_t` (an out-of-range value is
//!   `SBW_STATUS_BAD_ENUM`, not undefined behaviour); enum outputs are the
//!   C enums.
//! - Not thread-safe per object: one object, one caller at a time (as a
//!   1 kHz interrupt uses it).
#![cfg_attr(not(feature = "std"), no_std)]
// The C ABI is raw pointers: every `unsafe` block states its SAFETY.
#![allow(unsafe_code)]
#![deny(clippy::undocumented_unsafe_blocks)]

pub mod fault;
mod law;
pub mod limit_cycle;
pub mod open_loop;
pub mod params;
pub mod position;
pub mod status;
pub mod storage;
pub mod switchable;
pub mod torque;

/// Without `std` (firmware): a panic halts the core. sbw-core's per-period
/// code has no panicking path and every `*_init` error is a code, so this
/// is unreachable in practice; a halt (the drive's watchdog then takes the
/// actuator to its safe state) is the only safe reaction left.
#[cfg(all(not(feature = "std"), not(test)))]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    loop {
        core::hint::spin_loop();
    }
}
