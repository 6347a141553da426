//! A firmware-shaped user of `sbw-core`: build the torque controller (13)
//! once at start-up, then run one control period per loop iteration, as a
//! 1 kHz timer interrupt would.
//!
//! Not a board support package: there is no vector table and no peripheral
//! access; the measurement is read through `core::hint::black_box` (so the
//! compiler cannot constant-fold the loop) and the command is written the
//! same way. What it shows is what `sbw-core` costs in flash and that it
//! links for `thumbv7em-none-eabihf` without `std`, an allocator or
//! `unsafe` beyond the exported entry symbol.
//!
//! Budget of the period function [`control_period`]: one
//! `TorqueControl::<f32>::step` — two SVF sections of `G_ref⁻¹F` (9), the
//! PI law (13), saturation and anti-windup; no `f64`, no division, no
//! libm call.

#![no_std]
#![no_main]

use core::hint::black_box;
use core::panic::PanicInfo;

use sbw_core::control::{Controller, Limits, Measurement, TorqueControl};
use sbw_core::params::Params;

/// A panic halts the core; `step` itself never panics (sbw-core's
/// contract), only a failing start-up could get here.
#[panic_handler]
fn panic(_: &PanicInfo) -> ! {
    loop {
        core::hint::spin_loop();
    }
}

/// One 1 kHz period: measurement in, saturated motor torque out \[Nm\].
/// Kept out of line so its size is visible in the symbol table.
#[inline(never)]
fn control_period(c: &mut TorqueControl<f32>, m: &Measurement<f32>) -> f32 {
    c.step(m)
}

// `no_mangle` makes this the `_start` symbol the linker enters (the
// `unsafe_code` lint flags `no_mangle` because exported symbols can clash);
// nothing else in the crate is unsafe.
#[allow(unsafe_code)]
#[no_mangle]
/// Entry point: design the controller from the start parameters, then run
/// control periods forever.
pub extern "C" fn _start() -> ! {
    let p = Params::start();
    let limits = Limits {
        quantum: Some(Limits::SENSO_QUANTUM),
        ..Limits::default()
    };
    let Ok(mut c) = TorqueControl::<f32>::try_new(&p, &limits) else {
        panic!("invalid parameters")
    };
    loop {
        // θ_mot [rad] from the encoder, M_tb [Nm] from the torque sensor.
        let m = Measurement::new(black_box(0.0_f32), black_box(0.0_f32));
        black_box(control_period(&mut c, &m));
    }
}
