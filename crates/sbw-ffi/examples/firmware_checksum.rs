//! The host's checksums of the C firmware example (`examples/firmware-c`),
//! from sbw-core's **Rust API** (not the C ABI): the same measurement
//! sequence, controllers, switch schedule and monitor input as `main.c`,
//! printed in the firmware's `checksum <name> 0x…` format so that
//! `scripts/firmware_c.sh` can compare the two line by line.
//!
//! ```text
//! cargo run -p sbw-ffi --example firmware_checksum
//! ```

use sbw_core::control::{
    Controller, Haptic, Kind, LimitCycleConfig, LimitCycleMonitor, Limits, Measurement, OpenLoop,
    PositionControl, TorqueControl,
};
use sbw_core::params::Params;

const N: u32 = 2000;
const FNV_SEED: u32 = 2_166_136_261;

/// `main.c`'s `make_sequence`: small integers scaled by powers of two, one
/// rounding per sum, so C on the Cortex-M and Rust here agree bit for bit.
fn sequence() -> Vec<Measurement<f32>> {
    let mut lcg: u32 = 18;
    let mut noise = move || {
        lcg = lcg.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        ((lcg >> 8) as i32 - 8_388_608) as f32 * (1.0 / 8_388_608.0)
    };
    let tri = |k: u32| {
        let p = k % 1250;
        (if p < 625 { p } else { 1250 - p }) as i32 - 312
    };
    (0..N)
        .map(|k| {
            let a = tri(k) as f32 * (1.0 / 1024.0);
            let b = noise() * (1.0 / 4096.0);
            let c = tri(k + 200) as f32 * (1.0 / 128.0);
            let d = noise() * (1.0 / 32.0);
            Measurement::new(a + b, c + d)
        })
        .collect()
}

fn fnv(h: u32, u: f32) -> u32 {
    (h ^ u.to_bits()).wrapping_mul(16_777_619)
}

fn checksum<C: Controller<f32>>(mut c: C, seq: &[Measurement<f32>]) -> u32 {
    seq.iter().fold(FNV_SEED, |h, m| fnv(h, c.step(m)))
}

fn main() {
    let p = Params::rig();
    let l = Limits::default();
    let seq = sequence();
    println!(
        "checksum open_loop {:#010x}",
        checksum(OpenLoop::<f32>::try_new(&p, &l).unwrap(), &seq)
    );
    println!(
        "checksum torque {:#010x}",
        checksum(TorqueControl::<f32>::try_new(&p, &l).unwrap(), &seq)
    );
    println!(
        "checksum position {:#010x}",
        checksum(PositionControl::<f32>::try_new(&p, &l).unwrap(), &seq)
    );
    // Torque, then position, open loop and torque again, 500 periods each.
    let schedule = [Kind::Torque, Kind::Position, Kind::OpenLoop, Kind::Torque];
    let mut h = Haptic::<f32>::try_new(&p, &l, schedule[0]).unwrap();
    let mut sum = FNV_SEED;
    for (k, m) in seq.iter().enumerate() {
        if k % 500 == 0 && k > 0 {
            h.switch_to(schedule[k / 500], m).unwrap();
        }
        sum = fnv(sum, h.step(m));
    }
    println!("checksum switchable {sum:#010x}");
    // The monitor: the command turns into a 100 Hz ±7.5 Nm square wave at
    // k = 1000; the checksum is over the status codes (0, or 17 latched).
    let mut lc = LimitCycleMonitor::<f32>::new(&LimitCycleConfig::default(), p.ts).unwrap();
    let mut sum = FNV_SEED;
    for (k, m) in seq.iter().enumerate() {
        let cmd = if k < 1000 {
            m.m_tb
        } else if (k / 5) % 2 == 1 {
            -7.5
        } else {
            7.5
        };
        let status = if lc.observe(cmd, m.m_tb).is_some() {
            17.0
        } else {
            0.0
        };
        sum = fnv(sum, status);
    }
    println!("checksum limit_cycle {sum:#010x}");
}
