//! R10: the loops as a rig runs them — the ZOH plant at `T_s`, the
//! firmware's discrete controller, and 0 or 1 sample of command delay (one
//! CAN round trip). The paper's experiments ran stably at 1 kHz over CAN
//! (§III.C–D, §IV), so a calibration that is unstable there does not
//! reproduce the paper, whatever its continuous figures.
//!
//! The criterion (SPEC §7, fixed before it was judged): every loop of
//! SPEC §5 (`L_O`, `L_in,M`, `L_o,M`, `L_in,θ`, `L_o,θ`), arm none and
//! rigid, discrete with 0 and with 1 sample of delay, is stable
//! (closed-loop eigenvalues) with `PM ≥` [`R10_PM_DEG`] and `|GM| ≥`
//! [`R10_GM_DB`] wherever a gain margin exists (upper and lower); and
//! contact stability (24) holds in the sampled loop at 1 sample of delay
//! over `c_arm ∈` [`C_ARM_GRID`], both arms, torque and position control
//! ([`contact_stable_sampled`]).

use sbw_core::control::Kind;
use sbw_core::params::Params;

use crate::closedloop::contact_stable_sampled;
use crate::loops::{Loop, LoopSpec};
use crate::margins::loop_margins;
use crate::tune::C_ARM_GRID;
use crate::{AnalysisError, Arm, Domain};

/// R10's phase-margin floor \[deg\].
pub const R10_PM_DEG: f64 = 30.0;
/// R10's gain-margin floor, for the upper and the lower margin \[dB\].
pub const R10_GM_DB: f64 = 6.0;
/// The delays R10 judges \[samples\].
pub const R10_DELAYS: [u32; 2] = [0, 1];

/// One loop setting of R10.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampledLoop {
    /// Loop, arm, discrete, delay.
    pub spec: LoopSpec,
    /// Closed-loop eigenvalues inside the unit circle.
    pub stable: bool,
    /// Smallest PM over the gain crossovers \[deg\] (`None`: no crossover).
    pub pm_deg: Option<f64>,
    /// Upper gain margin \[dB\] (`None`: none).
    pub gm_upper_db: Option<f64>,
    /// Lower gain margin \[dB\], negative (`None`: none).
    pub gm_lower_db: Option<f64>,
}

impl SampledLoop {
    /// Meets R10's floors.
    #[must_use]
    pub fn ok(&self) -> bool {
        self.stable
            && self.pm_deg.is_none_or(|v| v >= R10_PM_DEG)
            && self.gm_upper_db.is_none_or(|v| v >= R10_GM_DB)
            && self.gm_lower_db.is_none_or(|v| v <= -R10_GM_DB)
    }

    /// How far below the floors (0 when [`Self::ok`]; 10 per unstable
    /// loop): the search penalty, per 10° of PM and 2 dB of GM.
    #[must_use]
    pub fn shortfall(&self) -> f64 {
        self.shortfall_against(R10_PM_DEG, R10_GM_DB)
    }

    /// [`Self::shortfall`] against other floors `pm_deg`, `gm_db` (a
    /// design that is to meet R10 with room to spare aims higher).
    #[must_use]
    pub fn shortfall_against(&self, pm_deg: f64, gm_db: f64) -> f64 {
        if !self.stable {
            return 10.0;
        }
        let pm = self.pm_deg.map_or(0.0, |v| ((pm_deg - v) / 10.0).max(0.0));
        let gu = self
            .gm_upper_db
            .map_or(0.0, |v| ((gm_db - v) / 2.0).max(0.0));
        let gl = self
            .gm_lower_db
            .map_or(0.0, |v| ((gm_db + v) / 2.0).max(0.0));
        pm + gu + gl
    }
}

/// The evidence of R10 for one parameter set.
#[derive(Clone, Debug, PartialEq)]
pub struct Sampled {
    /// 5 loops × 2 arms × [`R10_DELAYS`], in that order.
    pub loops: Vec<SampledLoop>,
    /// Sampled contact stability at 1 sample of delay:
    /// `[torque, position][none, rigid][c_arm index]`.
    pub contact: [[[bool; 5]; 2]; 2],
}

impl Sampled {
    /// Evaluate every setting on `p`.
    pub fn gather(p: &Params) -> Result<Self, AnalysisError> {
        let mut loops = Vec::with_capacity(20);
        for name in Loop::ALL {
            for arm in Arm::ALL {
                for d in R10_DELAYS {
                    let spec = LoopSpec::new(name, arm, Domain::Discrete, d);
                    let m = loop_margins(p, &spec)?;
                    loops.push(SampledLoop {
                        spec,
                        stable: m.stable,
                        pm_deg: m.pm_deg,
                        gm_upper_db: m.gm_upper_db,
                        gm_lower_db: m.gm_lower_db,
                    });
                }
            }
        }
        let mut contact = [[[false; 5]; 2]; 2];
        for (k, kind) in [Kind::Torque, Kind::Position].into_iter().enumerate() {
            for (a, arm) in Arm::ALL.into_iter().enumerate() {
                for (c, &c_arm) in C_ARM_GRID.iter().enumerate() {
                    let mut q = *p;
                    q.arm.c_arm = c_arm;
                    contact[k][a][c] = contact_stable_sampled(&q, kind, arm, 1)?;
                }
            }
        }
        Ok(Sampled { loops, contact })
    }

    /// Every loop and every contact case meets R10.
    #[must_use]
    pub fn met(&self) -> bool {
        self.loops.iter().all(SampledLoop::ok)
            && self.contact.iter().flatten().flatten().all(|&s| s)
    }

    /// The settings that miss R10.
    pub fn misses(&self) -> impl Iterator<Item = &SampledLoop> {
        self.loops.iter().filter(|l| !l.ok())
    }

    /// Sum of [`SampledLoop::shortfall`] plus 10 per unstable contact case.
    #[must_use]
    pub fn shortfall(&self) -> f64 {
        self.shortfall_against(R10_PM_DEG, R10_GM_DB)
    }

    /// [`Self::shortfall`] against other floors.
    #[must_use]
    pub fn shortfall_against(&self, pm_deg: f64, gm_db: f64) -> f64 {
        let c = self
            .contact
            .iter()
            .flatten()
            .flatten()
            .filter(|s| !**s)
            .count();
        self.loops
            .iter()
            .map(|l| l.shortfall_against(pm_deg, gm_db))
            .sum::<f64>()
            + 10.0 * c as f64
    }
}
