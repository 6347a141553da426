//! Interval calibration, the coherence gate, and the errors of a fit that
//! cannot be made.

use super::paper::TOL_IDEAL;
use super::*;

/// `n` samples of a white-noise motor torque command (held per period) into
/// the hands-off plant and the motor angle read with white noise of std
/// `noise`: the structure of test (c), cheap enough for many seeds.
fn held_noise_hands_off(p: &Params, n: usize, noise: f64, seed: u64) -> (Vec<f64>, Vec<f64>) {
    let mut plant = FohPlant::new(&plant::hands_off(p), p.ts, [true, false]);
    let mut r = SplitMix64::new(seed);
    let (mut u, mut y) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for _ in 0..n {
        let m = 0.3 * r.normal();
        u.push(m);
        y.push(plant.read()[1] + noise * r.normal());
        plant.step(&[0.0, m], &[0.0, m]);
    }
    (u, y)
}

#[test]
fn intervals_are_calibrated() {
    // 30 seeds of the same experiment (exact model, bins k ≥ 41 so leakage
    // is negligible, below the torsion mode): the standardised errors
    // z = (θ̂ − θ)/SE of J and b must look standard normal. Expected: RMS 1,
    // mean 0, 95 % inside the intervals. Tolerances for 60 values: RMS in
    // [0.7, 1.4] (±3.5 σ of the sample RMS), |mean| ≤ 0.5 (±3.9 σ), at least
    // 51 of 60 inside (P ≈ 1e-4 for a calibrated interval). Without the
    // window's bin-to-bin correlation in the covariance the RMS is ≈ 1.4.
    let p = Params::start();
    let (j, b) = (p.plant.j_mot, p.plant.b_mot);
    let model = Model::motor_with_wheel(WheelSide::from_plant(&p.plant));
    let opts = FitOptions::default().with_band(20.0, 50.0);
    let mut z = Vec::new();
    let mut inside = 0;
    for seed in 0..30 {
        let (u, y) = held_noise_hands_off(&p, 20_000, 1e-5, 7000 + seed);
        let fit = sysid::identify(&u, &y, &Welch::new(FS, 2048), &model, &opts)
            .unwrap()
            .1;
        z.push((fit.j.value - j) / fit.j.std_err);
        z.push((fit.b.value - b) / fit.b.std_err);
        inside += usize::from(fit.j.contains(j)) + usize::from(fit.b.contains(b));
    }
    let n = z.len() as f64;
    let mean = z.iter().sum::<f64>() / n;
    let rms = (z.iter().map(|v| v * v).sum::<f64>() / n).sqrt();
    println!(
        "z: mean {mean:+.3}, rms {rms:.3}, {inside} of {} inside",
        z.len()
    );
    assert!((0.7..=1.4).contains(&rms), "rms {rms}");
    assert!(mean.abs() <= 0.5, "mean {mean}");
    assert!(inside >= 51, "{inside} of 60 inside");
}

/// `θ` of the free motor `J θ̈ + b θ̇ = u` for a held input `u` (exact ZOH
/// recursion).
fn free_motor(j: f64, b: f64, u: &[f64]) -> Vec<f64> {
    let t = 1.0 / FS;
    let e = (-b / j * t).exp();
    let (a12, a22) = ((1.0 - e) * j / b, e);
    let (b1, b2) = ((t - a12) / b, (1.0 - e) / b);
    let (mut th, mut om) = (0.0, 0.0);
    u.iter()
        .map(|&v| {
            let y = th;
            let th1 = th + a12 * om + b1 * v;
            om = a22 * om + b2 * v;
            th = th1;
            y
        })
        .collect()
}

#[test]
fn coherence_gate_removes_an_uncorrelated_band() {
    // y = (free motor response to u) + an independent disturbance that
    // dominates around 50 Hz (white noise through a resonator). The gate
    // must drop every bin where the disturbance dominates and keep those
    // where it is negligible, and the fit must still recover J, b within 2 %.
    let (j, b) = (0.005, 0.05);
    let n = 60_000;
    let mut r = SplitMix64::new(99);
    let u: Vec<f64> = (0..n).map(|_| r.normal()).collect();
    let signal = free_motor(j, b, &u);
    let (w0, rr) = (2.0 * std::f64::consts::PI * 50.0 / FS, 0.98);
    let (mut d1, mut d2) = (0.0, 0.0);
    let disturbance: Vec<f64> = (0..n)
        .map(|_| {
            let d = 2.0 * rr * w0.cos() * d1 - rr * rr * d2 + 1e-4 * r.normal();
            d2 = d1;
            d1 = d;
            d
        })
        .collect();
    let y: Vec<f64> = signal
        .iter()
        .zip(&disturbance)
        .map(|(s, d)| s + d)
        .collect();
    let w = Welch::new(FS, 4096);
    let frf = sysid::h1(&u, &y, &w).unwrap();
    // The true disturbance-to-signal ratio per bin, from the separate parts.
    let (_, s_sig) = sysid::welch(&signal, &w).unwrap();
    let (_, s_dist) = sysid::welch(&disturbance, &w).unwrap();
    let band = (10.0, 100.0);
    let model = Model::passive().with_hold(InputHold::Zoh { delay_samples: 0 });
    let fit = sysid::fit(
        &frf,
        &model,
        &FitOptions::default().with_band(band.0, band.1),
    )
    .unwrap();
    let used: std::collections::BTreeSet<usize> = fit.bins.iter().map(|x| x.index).collect();
    let (mut dropped_dominated, mut dominated, mut kept_clean, mut clean) = (0, 0, 0, 0);
    for k in 0..frf.len() {
        let f = frf.freqs[k];
        if f < band.0 || f > band.1 {
            continue;
        }
        let ratio = s_dist[k] / s_sig[k];
        if ratio > 1.0 {
            dominated += 1;
            dropped_dominated += usize::from(!used.contains(&k));
        } else if ratio < 0.005 {
            clean += 1;
            kept_clean += usize::from(used.contains(&k));
        }
        // γ² ≈ 1/(1 + ratio): no bin with a large disturbance may be used.
        if used.contains(&k) {
            assert!(
                ratio < 0.2,
                "bin {f:.2} Hz used with disturbance ratio {ratio}"
            );
        }
    }
    println!(
        "dominated bins {dominated}, dropped {dropped_dominated}; clean bins {clean}, kept {kept_clean}; used {}",
        fit.bins_used
    );
    assert!(dominated >= 20, "{dominated}");
    assert_eq!(dropped_dominated, dominated);
    assert_eq!(kept_clean, clean);
    let (ej, eb) = (fit.j.value / j - 1.0, fit.b.value / b - 1.0);
    assert!(ej.abs() < TOL_IDEAL && eb.abs() < TOL_IDEAL, "{ej} {eb}");
    assert!(fit.j.contains(j) && fit.b.contains(b));
    // A gate at 0 keeps every bin of the band.
    let all = sysid::fit(
        &frf,
        &model,
        &FitOptions::default()
            .with_band(band.0, band.1)
            .with_coherence_min(0.0),
    )
    .unwrap();
    assert_eq!(all.bins_used, frf.passing(0.0, band.0, band.1).len());
    assert!(all.bins_used >= fit.bins_used + dominated);
}

#[test]
fn errors_are_reported_never_a_silent_fit() {
    let w = Welch::new(FS, 1024);
    let mut r = SplitMix64::new(5);
    let u: Vec<f64> = (0..20_000).map(|_| r.normal()).collect();
    let y = free_motor(0.005, 0.05, &u);
    let model = Model::passive().with_hold(InputHold::Zoh { delay_samples: 0 });
    let opts = FitOptions::default().with_band(40.0, 200.0);
    assert!(sysid::identify(&u, &y, &w, &model, &opts).is_ok());
    // Too short for one segment.
    let e = sysid::identify(&u[..1000], &y[..1000], &w, &model, &opts).unwrap_err();
    assert_eq!(
        e,
        SysIdError::TooShort {
            len: 1000,
            nperseg: 1024
        }
    );
    assert!(e.to_string().contains("too few samples"), "{e}");
    // Mismatched (e.g. a truncated channel).
    let e = sysid::identify(&u, &y[..19_999], &w, &model, &opts).unwrap_err();
    assert_eq!(
        e,
        SysIdError::LengthMismatch {
            input: 20_000,
            output: 19_999
        }
    );
    assert!(e.to_string().contains("lengths differ"), "{e}");
    // Non-finite samples.
    let mut bad = y.clone();
    bad[1234] = f64::NAN;
    let e = sysid::identify(&u, &bad, &w, &model, &opts).unwrap_err();
    assert_eq!(
        e,
        SysIdError::NonFinite {
            signal: "output",
            index: 1234
        }
    );
    assert!(e.to_string().contains("not finite"), "{e}");
    let mut bad = u.clone();
    bad[7] = f64::INFINITY;
    assert!(matches!(
        sysid::identify(&bad, &y, &w, &model, &opts),
        Err(SysIdError::NonFinite {
            signal: "input",
            index: 7
        })
    ));
    // Too weak an excitation: a torque so small that the motion stays near
    // the rig's encoder resolution (0.009°), which then reads mostly
    // quantisation noise.
    let weak: Vec<f64> = u.iter().map(|v| 1e-4 * v).collect();
    let mut enc = Sensors::rig(3);
    enc.angle_noise = 0.5 * enc.angle_step;
    let read: Vec<f64> = free_motor(0.005, 0.05, &weak)
        .iter()
        .map(|&th| enc.measure(th, 0.0).0)
        .collect();
    let e = sysid::identify(&weak, &read, &w, &model, &opts).unwrap_err();
    assert!(
        matches!(e, SysIdError::TooFewBins { required: 10, .. }),
        "{e:?}"
    );
    assert!(
        e.to_string().contains("excitation too weak to identify"),
        "{e}"
    );
    // Bad options and model parameters are refused too.
    let bad_opts = FitOptions::default().with_coherence_min(1.5);
    assert!(matches!(
        sysid::identify(&u, &y, &w, &model, &bad_opts),
        Err(SysIdError::InvalidOption { .. })
    ));
    let bad_model = Model::reference(-1.0, 0.2);
    assert!(matches!(
        sysid::identify(&u, &y, &w, &bad_model, &opts),
        Err(SysIdError::InvalidOption { .. })
    ));
}
