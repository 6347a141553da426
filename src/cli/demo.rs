//! `sbw demo`: the main job on built-in defaults.
//!
//! Until the controllers land this simulates the *passive* force-feedback
//! system (motor off, `M_mot = 0`) hands-on with the arm impedance (4)
//! following a driver manoeuvre, and prints the plant's modes, the
//! reference's characteristics and a summary of the run.

use std::path::PathBuf;

use clap::Args;
use sbw::core::params::Params;
use sbw::core::plant::{self, out, OversampledPlant};
use sbw::core::reference::Reference;

use super::{load_params, Error};

/// `sbw demo [--params FILE | --preset NAME] [--duration S]`
#[derive(Args)]
pub struct DemoArgs {
    /// Built-in preset name (default `start`).
    #[arg(long)]
    preset: Option<String>,
    /// Parameter file (TOML).
    #[arg(long)]
    params: Option<PathBuf>,
    /// Simulated time [s].
    #[arg(long, default_value_t = 10.0, allow_negative_numbers = true)]
    duration: f64,
}

fn modes_hz(a: &sbw::core::nalgebra::Matrix4<f64>) -> Vec<(f64, f64)> {
    // (natural frequency [Hz], damping ratio) of each complex pair; real
    // poles reported with ζ ≥ 1, the rigid-body pole at 0 Hz.
    let ev = a.complex_eigenvalues();
    let mut modes: Vec<(f64, f64)> = ev
        .iter()
        .filter(|l| l.im >= 0.0)
        .map(|l| {
            let wn = l.norm();
            let zeta = if wn > 1e-9 { -l.re / wn } else { 1.0 };
            (wn / (2.0 * std::f64::consts::PI), zeta)
        })
        .collect();
    modes.sort_by(|x, y| x.0.total_cmp(&y.0));
    modes
}

/// Run the demo.
pub fn run(args: &DemoArgs) -> Result<(), Error> {
    if !(args.duration > 0.0 && args.duration.is_finite() && args.duration <= 3600.0) {
        return Err(format!("--duration must be in (0, 3600] s, got {}", args.duration).into());
    }
    let p: Params = load_params(args.params.as_deref(), args.preset.as_deref())?;
    p.validate()?;
    let r = Reference::new(&p.reference)?;

    println!("sbw demo — passive force-feedback system (motor off), hands-on with arm impedance");
    println!();
    println!("reference G_ref (7) at 75 km/h:");
    println!(
        "  J_ref = {:.4} kg m², b_ref = {:.4} Nms/rad, c_ref = {:.3} Nm/rad (simplified inverse (17))",
        p.reference.j_ref(),
        p.reference.b_ref(),
        p.reference.c_ref()
    );
    let hz = |w: f64| w / (2.0 * std::f64::consts::PI);
    println!(
        "  yaw mode {:.3} Hz, pinion mode {:.3} Hz, zero {:.3} Hz; filter F: ω_f = {} rad/s, D_f = {}",
        hz(r.yaw.natural_frequency()),
        hz(r.pinion.natural_frequency()),
        hz(r.zero.natural_frequency()),
        p.reference.omega_f,
        p.reference.d_f
    );
    let (g32, gi32) = r.realise::<f32>(p.ts)?;
    println!(
        "  discrete at T_s = {} ms: DC gains G_ref {:.6} rad/Nm, G_ref⁻¹F {:.4} Nm/rad (f32 realisation)",
        p.ts * 1e3,
        g32.dc_gain(),
        gi32.dc_gain()
    );
    println!();
    println!("plant modes (continuous):");
    for (name, ss_a) in [
        ("hands-off", plant::hands_off(&p).a),
        ("rigid hands-on", plant::rigid(&p).a),
        ("arm impedance", plant::impedance(&p).a),
    ] {
        let modes: Vec<String> = modes_hz(&ss_a)
            .iter()
            .map(|&(f, z)| {
                if f < 1e-9 {
                    "rigid body (0 Hz)".to_string()
                } else if z >= 1.0 {
                    format!("real pole {f:.2} Hz")
                } else {
                    format!("{f:.2} Hz (ζ {z:.2})")
                }
            })
            .collect();
        println!("  {name:<15} {}", modes.join(", "));
    }

    // Driver manoeuvre: θ_s,req = 0.1 rad step at 0.5 s, then a 2 Hz sine of
    // 0.05 rad from half the run on; M_mot = 0 (passive).
    let ss = plant::impedance(&p);
    let n_sub = 10;
    let mut sim = OversampledPlant::<f64, 3, 6>::new(&ss, p.ts, n_sub)?;
    let steps = (args.duration / p.ts).round() as usize;
    let dt_sub = p.ts / f64::from(n_sub);
    let (mut peak_tb, mut peak_arm, mut peak_rate) = (0.0f64, 0.0f64, 0.0f64);
    let mut last = [0.0; 6];
    for k in 0..steps {
        let t0 = k as f64 * p.ts;
        last = sim.step_with(|i| {
            let t = t0 + f64::from(i) * dt_sub;
            let w = 2.0 * std::f64::consts::PI * 2.0;
            let (mut th, mut om) = (if t >= 0.5 { 0.1 } else { 0.0 }, 0.0);
            if t >= args.duration / 2.0 {
                th += 0.05 * (w * t).sin();
                om += 0.05 * w * (w * t).cos();
            }
            [th, om, 0.0]
        });
        peak_tb = peak_tb.max(last[out::M_TB].abs());
        peak_arm = peak_arm.max(last[out::M_ARM].abs());
        peak_rate = peak_rate.max(last[out::OMEGA_MOT].abs());
    }
    println!();
    println!(
        "passive run: {} s at 1/T_s = {:.0} Hz, {} ZOH sub-steps per period, driver step 0.1 rad + 2 Hz sine",
        args.duration,
        1.0 / p.ts,
        n_sub
    );
    println!("  peak |M_tb|   {peak_tb:.4} Nm");
    println!("  peak |M_arm|  {peak_arm:.4} Nm");
    println!("  peak |ω_mot|  {peak_rate:.4} rad/s");
    println!(
        "  final θ_s {:.4} rad, θ_mot {:.4} rad, M_tb {:.4} Nm",
        last[out::THETA_S],
        last[out::THETA_MOT],
        last[out::M_TB]
    );
    println!();
    println!("The haptic controllers (open loop, torque, position) are not in this build yet.");
    Ok(())
}
