//! R9's evidence: the paper's three identification tests (§II.D, Fig. 2)
//! run on simulated logs of the parameter set itself, with the rig's
//! sensors (0.009° encoder and 0.01 Nm torque quantisation) plus white
//! sensor noise (σ 1e-4 rad, 5e-3 Nm), and the identified `J_mot`, `b_mot`
//! compared with the true values: relative error and whether the truth
//! lies inside the reported 95 % interval.
//!
//! | test | loop | excitation |
//! |---|---|---|
//! | (a) passive | motor off, arm impedance (4) | driver, band-limited noise 0.2 rad RMS to 40 Hz |
//! | (b) reference | `M_mot = c_ref θ_mot + k_ref ω_mot` (12 Nm/rad, 0.2 Nms/rad) | driver, 0.1 rad RMS to 40 Hz |
//! | (c) motor | hands off, noise torque on the motor (known wheel side) | 0.3 Nm RMS to 60 Hz |
//!
//! Each is [`R9_SECONDS`] at 1 kHz, seed fixed. (`tests/identify.rs`
//! checks the same plans over random motors with a coverage rule.)

use sbw_core::excitation::Excitation;
use sbw_core::params::Params;
use sbw_core::plant::Config;
use sbw_core::sensor::Sensors;

use crate::sim::{self, ClosedLoop, Law, Options, Trace};
use crate::sysid::plan::{MotorModel, Plan, Signal};
use crate::sysid::{Estimate, WheelSide};
use crate::AnalysisError;

/// Length of each simulated identification run \[s\].
pub const R9_SECONDS: f64 = 30.0;

/// One test's result.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IdentResult {
    /// `(a) passive`, `(b) reference`, `(c) motor`.
    pub test: &'static str,
    /// Identified `J_mot` \[kg m²\].
    pub j_mot: Estimate,
    /// Identified `b_mot` \[Nms/rad\].
    pub b_mot: Estimate,
}

fn column(trace: &Trace, s: Signal) -> Result<&[f64], AnalysisError> {
    let name = format!("{}.{}", s.topic.trim_start_matches('/'), s.field);
    trace.column(&name).ok_or(AnalysisError::Unsupported {
        what: "an identification signal missing from the trace",
    })
}

/// Run the three tests on `p` (module docs).
pub fn identification(p: &Params) -> Result<[IdentResult; 3], AnalysisError> {
    let fs = 1.0 / p.ts;
    let (c_ref, k_ref) = (12.0, 0.2);
    let noise = |rms: f64, cutoff_hz: f64| Excitation::Noise { rms, cutoff_hz };
    let cases: [(&str, Config, Law<f64>, Excitation, Plan); 3] = [
        (
            "(a) passive",
            Config::Impedance,
            Law::Off,
            noise(0.2, 40.0),
            Plan::passive(fs),
        ),
        (
            "(b) reference",
            Config::Impedance,
            Law::Reference { c_ref, k_ref },
            noise(0.1, 40.0),
            Plan::reference(fs, c_ref, k_ref, p.plant.k_tb, 0),
        ),
        (
            "(c) motor",
            Config::HandsOff,
            Law::Motor,
            noise(0.3, 60.0),
            Plan::motor(fs, WheelSide::from_plant(&p.plant), 0, MotorModel::Wheel),
        ),
    ];
    let mut sensors = Sensors::rig(0);
    sensors.angle_noise = 1e-4;
    sensors.torque_noise = 5e-3;
    let options = Options {
        sensors,
        ..Options::default()
    };
    let bad = AnalysisError::Unsupported {
        what: "the R9 identification run could not be built or fitted",
    };
    let mut out = Vec::with_capacity(3);
    for (k, (test, config, law, ex, plan)) in cases.into_iter().enumerate() {
        let mut s = ClosedLoop::new(p, config, law, ex, 9 + k as u64, options).map_err(|_| bad)?;
        let n = (R9_SECONDS * fs).round() as usize;
        let trace = sim::run(&mut s, n, |_, _| {}, |_, _| {});
        let id = plan
            .identify(column(&trace, plan.input)?, column(&trace, plan.output)?)
            .map_err(|_| bad)?;
        out.push(IdentResult {
            test,
            j_mot: id.j_mot,
            b_mot: id.b_mot,
        });
    }
    out.try_into().map_err(|_| bad)
}
