//! The loop transfer functions of SPEC §5 as state-space interconnections.
//!
//! With `P_tb = M_tb/M_mot`, `P_θ = θ_mot/M_mot` of the plant ([`blocks`]),
//! `C_M = K_p,M + K_i,M/s` (13), `G_Fb,θ = −C_θ`,
//! `C_θ = K_p,θ + K_i,θ/s + F(K_d,θ s + K_d2,θ s²)` (29), `H` the optional
//! filter on the measured `M_tb` of torque control (`H = 1` in the paper;
//! [`blocks::torque_feedback`]) and `Δ = z⁻ⁿ` the command delay (discrete
//! only; `Δ = 1` otherwise):
//!
//! | [`Loop`] | eq | `L` | broken at |
//! |---|---|---|---|
//! | `O` | (12) | `−G_ref⁻¹F · P_θ · Δ` | `M_mot` of the open loop (9) |
//! | `InM` | (20) | `C_M · H · P_tb · Δ` | `M_mot` of the torque loop without reference |
//! | `OM` | (22) | `C_M · (H · P_tb − G_ref⁻¹F · P_θ) · Δ` | `M_mot` of torque control (13) |
//! | `InTheta` | (35) | `G_Fb,θ · P_θ · Δ` | `M_mot` of the position loop without reference |
//! | `OTheta` | (37) | `G_Fb,θ · (P_θ − G_ref · P_tb) · Δ` | `M_mot` of position control (25) |
//!
//! In each case `M_mot = −L M_mot` around the loop, so the closed loop is `L`
//! under unity negative feedback and its poles are the roots of `1 + L = 0`.
//! `P_tb − G_ref⁻¹F · P_θ` is one plant with two outputs followed by the
//! combiner `[1, −G_ref⁻¹F]`, never two copies of the plant, so the
//! interconnection has exactly the states of the physical loop
//! (`L_in,M` uses the 3-state torque channel, see [`blocks`]).
//!
//! The contact-stability loop `L_d` (24) closes the controller first and is
//! in [`super::closedloop`].

use core::fmt;

use nalgebra::DMatrix;

use super::blocks;
use super::lti::Lti;
use super::{AnalysisError, Arm, Domain};
use sbw_core::params::Params;

/// One of the loops of SPEC §5 broken at the motor-torque command.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Loop {
    /// `L_O` (12), open loop.
    O,
    /// `L_in,M` (20), torque inner loop.
    InM,
    /// `L_o,M` (22), torque control with the reference.
    OM,
    /// `L_in,θ` (35), position inner loop.
    InTheta,
    /// `L_o,θ` (37), position control with the reference.
    OTheta,
}

impl Loop {
    /// All five.
    pub const ALL: [Loop; 5] = [Loop::O, Loop::InM, Loop::OM, Loop::InTheta, Loop::OTheta];

    /// The JSON schema's name: `L_O`, `L_in_M`, `L_o_M`, `L_in_theta`,
    /// `L_o_theta`.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Loop::O => "L_O",
            Loop::InM => "L_in_M",
            Loop::OM => "L_o_M",
            Loop::InTheta => "L_in_theta",
            Loop::OTheta => "L_o_theta",
        }
    }

    /// The paper's equation number.
    #[must_use]
    pub const fn equation(self) -> u8 {
        match self {
            Loop::O => 12,
            Loop::InM => 20,
            Loop::OM => 22,
            Loop::InTheta => 35,
            Loop::OTheta => 37,
        }
    }
}

impl fmt::Display for Loop {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// An unknown loop name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct UnknownLoop;

impl fmt::Display for UnknownLoop {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("unknown loop (expected L_O, L_in_M, L_o_M, L_in_theta or L_o_theta)")
    }
}

impl std::error::Error for UnknownLoop {}

impl core::str::FromStr for Loop {
    type Err = UnknownLoop;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Loop::ALL
            .into_iter()
            .find(|l| l.name() == s)
            .ok_or(UnknownLoop)
    }
}

/// Which loop, in which setting.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct LoopSpec {
    /// The loop.
    pub name: Loop,
    /// Arm setting of the plant.
    pub arm: Arm,
    /// Continuous design or discrete implementation.
    pub domain: Domain,
    /// Samples of command delay (discrete only; must be 0 for continuous).
    pub delay_samples: u32,
}

/// Delays beyond this many samples are rejected (the state grows with it).
pub const MAX_DELAY_SAMPLES: u32 = 16;

impl LoopSpec {
    /// Bundle the four.
    #[must_use]
    pub const fn new(name: Loop, arm: Arm, domain: Domain, delay_samples: u32) -> Self {
        LoopSpec {
            name,
            arm,
            domain,
            delay_samples,
        }
    }

    /// The six settings of one loop: arm none/rigid × (continuous,
    /// discrete with 0 and with 1 sample of command delay).
    #[must_use]
    pub fn settings(name: Loop) -> [LoopSpec; 6] {
        let mut out = [LoopSpec::new(name, Arm::None, Domain::Continuous, 0); 6];
        let mut i = 0;
        for arm in Arm::ALL {
            for (domain, d) in [
                (Domain::Continuous, 0),
                (Domain::Discrete, 0),
                (Domain::Discrete, 1),
            ] {
                out[i] = LoopSpec::new(name, arm, domain, d);
                i += 1;
            }
        }
        out
    }

    pub(crate) fn check(&self) -> Result<(), AnalysisError> {
        if self.domain == Domain::Continuous && self.delay_samples != 0 {
            return Err(AnalysisError::Unsupported {
                what: "a sample delay in the continuous domain",
            });
        }
        if self.delay_samples > MAX_DELAY_SAMPLES {
            return Err(AnalysisError::Unsupported {
                what: "more than 16 samples of delay",
            });
        }
        Ok(())
    }
}

/// The command delay `Δ` of a spec (identity in the continuous domain).
pub fn command_delay(p: &Params, spec: &LoopSpec) -> Result<Lti, AnalysisError> {
    match spec.domain {
        Domain::Continuous => Ok(Lti::gain(1.0, None)),
        Domain::Discrete => blocks::delay(spec.delay_samples, p.ts),
    }
}

/// `[1, −G]` acting on `[M_tb, θ_mot]`-like pairs: `y = u₀ − G u₁`, or with
/// `swap` `y = u₁ − G u₀`.
fn combiner(g: &Lti, swap: bool) -> Result<Lti, AnalysisError> {
    let dt = g.dt;
    let one = Lti::gain(1.0, dt);
    let pair = if swap {
        g.append(&one)?
    } else {
        one.append(g)?
    };
    let sign = if swap { [-1.0, 1.0] } else { [1.0, -1.0] };
    pair.series(&Lti::gain_matrix(DMatrix::from_row_slice(1, 2, &sign), dt))
}

/// Build the loop transfer function `L` of `spec` as a SISO state-space
/// model (input and output: the motor-torque command). Validates `p`.
pub fn loop_system(p: &Params, spec: &LoopSpec) -> Result<Lti, AnalysisError> {
    p.validate()?;
    spec.check()?;
    let (arm, dom) = (spec.arm, spec.domain);
    let delay = command_delay(p, spec)?;
    let l = match spec.name {
        Loop::O => {
            let path = blocks::plant_theta(p, arm, dom)?.series(&blocks::g_ref_inv_f(p, dom)?)?;
            delay.series(&path.scaled(-1.0))?
        }
        Loop::InM => delay
            .series(&blocks::plant_tb(p, arm, dom)?)?
            .series(&blocks::torque_feedback(p, dom)?)?
            .series(&blocks::torque_law(p, dom)?)?,
        Loop::OM => {
            // [M_tb, θ_mot] → [H M_tb, θ_mot] → H M_tb − G_ref⁻¹F θ_mot
            let comb = combiner(&blocks::g_ref_inv_f(p, dom)?, false)?;
            let h = blocks::torque_feedback(p, dom)?.append(&Lti::gain(1.0, comb.dt))?;
            delay
                .series(&blocks::plant_tb_theta(p, arm, dom)?)?
                .series(&h)?
                .series(&comb)?
                .series(&blocks::torque_law(p, dom)?)?
        }
        Loop::InTheta => delay
            .series(&blocks::plant_theta(p, arm, dom)?)?
            .series(&blocks::position_law(p, dom)?.scaled(-1.0))?,
        Loop::OTheta => {
            // [M_tb, θ_mot] → θ_mot − G_ref M_tb
            let comb = combiner(&blocks::g_ref(p, dom)?, true)?;
            delay
                .series(&blocks::plant_tb_theta(p, arm, dom)?)?
                .series(&comb)?
                .series(&blocks::position_law(p, dom)?.scaled(-1.0))?
        }
    };
    Ok(l)
}

/// The closed loop of `spec`: `L` under unity negative feedback, i.e. the
/// complementary sensitivity `T = L/(1 + L)` whose poles are the roots of
/// `1 + L = 0` (and, being built from the physical interconnection, every
/// mode of the loop).
pub fn closed_loop(p: &Params, spec: &LoopSpec) -> Result<Lti, AnalysisError> {
    loop_system(p, spec)?.unity_feedback()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Complex;

    fn at(l: &Lti, w: f64) -> Complex<f64> {
        l.freqresp_siso(w).unwrap()
    }

    #[test]
    fn loops_are_the_products_of_their_parts() {
        let p = Params::start();
        for arm in Arm::ALL {
            for dom in [Domain::Continuous, Domain::Discrete] {
                let pl = blocks::plant_tb_theta(&p, arm, dom).unwrap();
                let gi = blocks::g_ref_inv_f(&p, dom).unwrap();
                let g = blocks::g_ref(&p, dom).unwrap();
                let cm = blocks::torque_law(&p, dom).unwrap();
                let ct = blocks::position_law(&p, dom).unwrap();
                for &w in &[0.7, 30.0, 250.0, 1500.0] {
                    let r = pl.freqresp(w).unwrap();
                    let (ptb, pth) = (r[(0, 0)], r[(1, 0)]);
                    let (gi, g, cm, ct) = (at(&gi, w), at(&g, w), at(&cm, w), at(&ct, w));
                    let want = [
                        (Loop::O, -gi * pth),
                        (Loop::InM, cm * ptb),
                        (Loop::OM, cm * (ptb - gi * pth)),
                        (Loop::InTheta, -ct * pth),
                        (Loop::OTheta, -ct * (pth - g * ptb)),
                    ];
                    for (name, v) in want {
                        let l = loop_system(&p, &LoopSpec::new(name, arm, dom, 0)).unwrap();
                        let got = at(&l, w);
                        assert!(
                            (got - v).norm() < 1e-10 * v.norm(),
                            "{name} {arm} {dom} {w}: {got} {v}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn one_sample_delay_multiplies_by_z_inverse() {
        let p = Params::start();
        let l0 = loop_system(
            &p,
            &LoopSpec::new(Loop::OM, Arm::Rigid, Domain::Discrete, 0),
        )
        .unwrap();
        let l1 = loop_system(
            &p,
            &LoopSpec::new(Loop::OM, Arm::Rigid, Domain::Discrete, 1),
        )
        .unwrap();
        let w = 123.0;
        let z1 = Complex::new((w * p.ts).cos(), -(w * p.ts).sin());
        assert!((at(&l1, w) - at(&l0, w) * z1).norm() < 1e-12 * at(&l0, w).norm());
        assert_eq!(
            loop_system(
                &p,
                &LoopSpec::new(Loop::O, Arm::None, Domain::Continuous, 1)
            ),
            Err(AnalysisError::Unsupported {
                what: "a sample delay in the continuous domain"
            })
        );
    }

    #[test]
    fn bad_parameters_are_errors_not_panics() {
        let mut p = Params::start();
        p.plant.j_mot = f64::NAN;
        let e = loop_system(
            &p,
            &LoopSpec::new(Loop::O, Arm::None, Domain::Continuous, 0),
        )
        .unwrap_err();
        assert_eq!(e.to_string(), "parameter `j_mot` is not finite");
    }

    #[test]
    fn names_round_trip() {
        for l in Loop::ALL {
            assert_eq!(l.name().parse::<Loop>(), Ok(l));
        }
    }
}
