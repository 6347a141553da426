//! Figures of merit of a run (std): how well the motor renders the
//! steering-feel reference, and what it cost in torque.
//!
//! * **Tracking deviation per band.** H1 estimates (Welch, Hann, 50 %
//!   overlap; [`crate::sysid::frf::h1`]) of `M_tb → θ_mot` and
//!   `M_tb → ω_mot` from the run, compared with the reference `G_ref(jω)`
//!   and `jω G_ref(jω)` (Fig. 6a, b): per band (0.2–2, 2–5, 5–10 Hz) the RMS
//!   magnitude error in dB and the RMS phase error in degrees over the bins
//!   whose coherence is at least 0.95. Input: the measured `M_tb`; outputs:
//!   the measured `θ_mot` and the drive's `ω_mot`.
//! * **RMS tracking error** `θ_mot − G_ref M_tb` in the time domain (the
//!   measured torque filtered through the discrete reference in `f64`).
//! * Peak and RMS motor command, the fraction of periods in saturation, and
//!   whether a fault latched or a signal became non-finite.

use std::vec::Vec;

use nalgebra::Complex;

use super::run::Trace;
use crate::sysid::frf::h1;
use crate::sysid::{SysIdError, Welch};
use sbw_core::params::Params;
use sbw_core::reference::Reference;

/// The frequency bands of the comparison \[Hz\].
pub const BANDS: [(f64, f64); 3] = [(0.2, 2.0), (2.0, 5.0), (5.0, 10.0)];

/// The coherence gate of the estimates (paper §II.C).
pub const COHERENCE: f64 = 0.95;

/// Deviation from the reference in one band.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BandDeviation {
    /// Lower edge \[Hz\].
    pub f_lo: f64,
    /// Upper edge \[Hz\].
    pub f_hi: f64,
    /// RMS of `20 log10 |H / H_ref|` over the bins kept \[dB\] (NaN if none).
    pub mag_db: f64,
    /// RMS of the wrapped phase difference \[deg\] (NaN if none).
    pub phase_deg: f64,
    /// Bins with `γ² ≥ 0.95` in the band.
    pub bins: usize,
}

/// Figures of merit of one run.
#[derive(Clone, Debug, PartialEq)]
pub struct Metrics {
    /// `M_tb → θ_mot` against `G_ref`, per [`BANDS`] entry.
    pub theta: [BandDeviation; 3],
    /// `M_tb → ω_mot` against `jω G_ref`, per [`BANDS`] entry.
    pub omega: [BandDeviation; 3],
    /// RMS of `θ_mot − G_ref M_tb` \[rad\].
    pub rms_tracking_error: f64,
    /// RMS of `G_ref M_tb` \[rad\] (to normalise the error).
    pub rms_reference: f64,
    /// Peak `|M_mot|` \[Nm\].
    pub peak_torque: f64,
    /// RMS `M_mot` \[Nm\].
    pub rms_torque: f64,
    /// RMS of the command's content above [`HF_HZ`] \[Nm\] (Welch PSD,
    /// 1024-sample Hann segments, integrated over the bins above
    /// [`HF_HZ`]): a limit cycle or a buzz the driver feels; the driver's
    /// own excitation ends at 10 Hz.
    pub hf_command_rms: f64,
    /// Peak `|M_mot|` after the first [`SETTLE_S`] \[Nm\]: the steady state.
    pub steady_peak_torque: f64,
    /// Fraction of periods with a limited command.
    pub saturation_fraction: f64,
    /// A fault latched during the run.
    pub faulted: bool,
    /// Every logged signal stayed finite.
    pub finite: bool,
}

fn col<'a>(trace: &'a Trace, name: &str) -> &'a [f64] {
    trace.column(name).unwrap_or(&[])
}

fn rms(v: &[f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
}

fn wrap_deg(mut d: f64) -> f64 {
    while d > 180.0 {
        d -= 360.0;
    }
    while d <= -180.0 {
        d += 360.0;
    }
    d
}

fn deviation(
    u: &[f64],
    y: &[f64],
    cfg: &Welch,
    reference: impl Fn(f64) -> Complex<f64>,
) -> Result<[BandDeviation; 3], SysIdError> {
    let frf = h1(u, y, cfg)?;
    let mut out = [BandDeviation {
        f_lo: 0.0,
        f_hi: 0.0,
        mag_db: f64::NAN,
        phase_deg: f64::NAN,
        bins: 0,
    }; 3];
    for (o, &(lo, hi)) in out.iter_mut().zip(&BANDS) {
        o.f_lo = lo;
        o.f_hi = hi;
        let bins = frf.passing(COHERENCE, lo, hi);
        if bins.is_empty() {
            continue;
        }
        let (mut m2, mut p2) = (0.0, 0.0);
        for &k in &bins {
            let r = frf.h[k] / reference(frf.freqs[k]);
            let db = 20.0 * r.norm().log10();
            let ph = wrap_deg(r.arg().to_degrees());
            m2 += db * db;
            p2 += ph * ph;
        }
        let n = bins.len() as f64;
        o.mag_db = (m2 / n).sqrt();
        o.phase_deg = (p2 / n).sqrt();
        o.bins = bins.len();
    }
    Ok(out)
}

/// The corner of [`Metrics::hf_command_rms`] \[Hz\].
pub const HF_HZ: f64 = 40.0;

/// The start-up time [`Metrics::steady_peak_torque`] leaves out \[s\].
pub const SETTLE_S: f64 = 1.0;

/// RMS of `x`'s content above `hz` (Welch PSD integrated over the bins
/// above `hz`; sampled at `fs`). 0 for a run shorter than one segment.
pub fn band_rms_above(x: &[f64], fs: f64, hz: f64) -> Result<f64, SysIdError> {
    let nperseg = 1024usize;
    if x.len() < nperseg {
        return Ok(0.0);
    }
    let (f, pxx) = crate::sysid::welch::welch(x, &Welch::new(fs, nperseg))?;
    let df = fs / nperseg as f64;
    let power: f64 = f
        .iter()
        .zip(&pxx)
        .filter(|(f, _)| **f > hz)
        .map(|(_, p)| p * df)
        .sum();
    Ok(power.sqrt())
}

/// Compute the metrics of `trace`, a run with parameters `p`.
pub fn metrics(trace: &Trace, p: &Params) -> Result<Metrics, SysIdError> {
    let r = Reference::new(&p.reference).map_err(|_| SysIdError::InvalidOption {
        field: "reference",
        reason: "must be a valid reference",
    })?;
    let m_tb = col(trace, "measurement.m_tb");
    let theta = col(trace, "measurement.theta_mot");
    let omega = col(trace, "plant.omega_mot");
    let cmd = col(trace, "command.m_mot");
    let fs = 1.0 / p.ts;
    // Resolution below the 0.2 Hz band edge when the run allows it.
    let mut nperseg = 8192usize;
    while nperseg > 256 && nperseg * 4 > m_tb.len() {
        nperseg /= 2;
    }
    let cfg = Welch::new(fs, nperseg);
    let g = |hz: f64| r.g_ref(Complex::new(0.0, 2.0 * core::f64::consts::PI * hz));
    let theta_dev = deviation(m_tb, theta, &cfg, g)?;
    let omega_dev = deviation(m_tb, omega, &cfg, |hz| {
        Complex::new(0.0, 2.0 * core::f64::consts::PI * hz) * g(hz)
    })?;

    // Time-domain tracking error against the discrete reference in f64.
    let mut g_ref = r
        .g_ref_sos(p.ts)
        .map_err(|_| SysIdError::InvalidOption {
            field: "ts",
            reason: "reference must discretise",
        })?
        .df2t::<f64>();
    let reference: Vec<f64> = m_tb.iter().map(|&m| g_ref.process(m)).collect();
    let err: Vec<f64> = theta.iter().zip(&reference).map(|(a, b)| a - b).collect();

    let saturated = col(trace, "controller.saturated");
    let finite = trace
        .columns
        .iter()
        .all(|c| c.iter().all(|v| v.is_finite()));
    Ok(Metrics {
        theta: theta_dev,
        omega: omega_dev,
        rms_tracking_error: rms(&err),
        rms_reference: rms(&reference),
        peak_torque: cmd.iter().fold(0.0, |m, v| m.max(v.abs())),
        hf_command_rms: band_rms_above(cmd, fs, HF_HZ)?,
        steady_peak_torque: cmd
            .iter()
            .skip((SETTLE_S * fs).round() as usize)
            .fold(0.0, |m, v| m.max(v.abs())),
        rms_torque: rms(cmd),
        saturation_fraction: saturated.iter().filter(|&&s| s > 0.5).count() as f64
            / saturated.len().max(1) as f64,
        faulted: col(trace, "controller.fault").iter().any(|&f| f > 0.5),
        finite,
    })
}
