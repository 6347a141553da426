//! The frequency-response models of the paper's three identification tests
//! (§II.D, Fig. 2), each a function of `P(s) = J s² + b s` with the unknown
//! `θ = (J, b)`, and the sampled-data correction of a held input.
//!
//! | test | [`Test`] | input → output | model `M(jω)` | linear in `θ` as |
//! |---|---|---|---|---|
//! | (a) passive, `M_mot = 0` | `Passive` | `M_tb → θ_mot` | `Z / P` (5) | `Z / H = P` |
//! | (b) reference `M_mot = c_ref θ_mot + k_ref ω_mot` | `Reference` | `M_mot → M_tb` | `Z + P (1 − a/J) / R + g/J` (6) | `(H − Z − g/J) R + a s² + a (b/J) s = P` |
//! | (c) hands-off motor excitation, paper's form | `MotorLumped` | `M_mot → θ_mot` | `−Z / P` | `−Z / H = P` |
//! | (c) hands-off, wheel side known | `MotorWithWheel` | `M_mot → θ_mot` | `−Z / (P + Q)` | `−Z / H − Q = P` |
//!
//! `Z` is the [`InputHold`] factor (1 for an input sampled from a continuous
//! signal such as `M_tb`). In (b) `R = k_ref s + c_ref` and `a = g = 0` give
//! the paper's continuous (6); the sampled law and the sampled torque sensor
//! need the small corrections `a`, `g` derived below ([`ReferenceLaw`]). `Q(s) = K Z_s / (Z_s + K)` with
//! `K = k_tb s + c_tb`, `Z_s = J_s s² + b_s s` is the impedance the wheel
//! presents to the motor through the torsion bar in the hands-off plant
//! ([`WheelSide`]).
//!
//! ## What test (c) identifies
//!
//! Hands off (SPEC §2 with `J_w = J_s`, `M_ext = 0`): the wheel obeys
//! `Z_s θ_s = −M_tb`, the bar `M_tb = K (θ_s − θ_mot)`, so
//! `θ_s = K θ_mot / (Z_s + K)` and `M_tb = −Q θ_mot`. With (2),
//! `P θ_mot = M_tb − M_mot`:
//!
//! ```text
//! θ_mot / M_mot = −1 / (P + Q),     Q = K Z_s / (Z_s + K).
//! ```
//!
//! Well below the torsion mode (`|Z_s| ≪ |K|`) `Q = Z_s (1 − Z_s/K + …) ≈ Z_s`,
//! and the paper's form `−1/(J s² + b s)` holds with
//! **`J = J_mot + J_s` and `b = b_mot + b_s`**: the wheel moves with the
//! motor and its inertia and damping are lumped in. It does *not* identify
//! `J_mot` alone. The next term, `−Z_s²/K`, makes the apparent inertia grow
//! with frequency, `J(ω) ≈ J_mot + J_s + J_s² ω² / c_tb`: a relative error
//! `ε(ω) = J_s² ω² / (c_tb (J_mot + J_s))`, and the apparent damping by
//! `2 J_s b_s ω² / c_tb`; [`lumped_band_limit`] turns both into the highest
//! frequency a fit in the paper's form may use. Well *above* the torsion mode `Q → K` and the
//! response tends to `−1/(J_mot s² + (b_mot + k_tb) s + c_tb)`, where `J_mot`
//! alone would show, against the bar's stiffness. `MotorWithWheel` uses the
//! exact `Q` with known wheel-side parameters and identifies `J_mot`, `b_mot`
//! themselves at every frequency. An external wheel torque `M_ext` (the
//! low-amplitude disturbance) is uncorrelated with `M_mot` and only lowers
//! the coherence.
//!
//! ## The held input (sampled-data correction)
//!
//! A command (`M_mot` in tests (b), (c)) is held by the drive for a whole
//! period `T` after it is sampled at `k T`, possibly after `d` periods of
//! transport delay. For the sequences sampled at `k T`, in the band well
//! below Nyquist (aliasing of the low-pass plant neglected, relative size
//! `~(f/fs)³` for (c)), the held torque acts as the continuous input times
//! `Z(ω) = e^{−jωT(d + ½)} · sin(ωT/2)/(ωT/2)`. In (b) the `1` of (6) is the
//! motor torque reaching the bar directly, so it becomes `Z` (one half
//! sample of delay is a 1.8° phase lag at 10 Hz, comparable to the phase
//! that `b_mot` produces, so this is not negligible).
//!
//! ## The sampled reference law of test (b)
//!
//! The held torque `M_c` makes the motor's acceleration jump at every
//! sample instant, so its *rate* has a kink there and is not the smooth
//! signal whose samples the continuous (6) assumes. At the high frequencies
//! `ν = ω + m 2π/T` (`m ≠ 0`) of the aliases the motor is a free inertia,
//! `Θ(ν) ≈ M_c(ν) / (J_mot ν²)`, and summing the aliases of
//! `jν Θ(ν) = j M_c(ν) / (J_mot ν)` gives, for the sampled sequences,
//!
//! ```text
//! ω_mot[·] = jω θ_mot[·] + (j/J_mot) S(ω) M_mot[·],
//! S(ω) = (T/2) e^{−jωT(d+½)} (1/sin x − sin x / x²) ≈ ωT²/12,   x = ωT/2
//! ```
//!
//! (using `Σ_m 1/(x + mπ)² = 1/sin² x`; the angle's own aliases are of
//! relative size `(ωT)⁴/240`, negligible). Two sampled signals of test (b)
//! contain the rate:
//!
//! * the law, with the drive's instantaneous rate `ω_mot(kT)`
//!   ([`Rate::Instantaneous`]): `θ_mot / M_mot = (1 − a/J_mot) / R`,
//!   `a = j k_ref S(ω)`. A backward difference `(θ[k] − θ[k−1])/T`
//!   ([`Rate::BackwardDifference`]) is exact with
//!   `R = c_ref + k_ref (1 − e^{−jωT})/T`, `a = 0`;
//! * the torque sensor, `M_tb = c_tb (θ_s − θ_mot) + k_tb (ω_s − ω_mot)`:
//!   the bar damping passes the motor's rate kinks, adding
//!   `g / J_mot`, `g = −j k_tb S(ω)`, to `M_tb / M_mot`
//!   ([`ReferenceLaw::k_tb`], 0 = neglected).
//!
//! Both are `O(T²)`, yet they matter: in (6) the damping is seen against the
//! half-sample lag of `Z`, `Im(M_tb/M_mot) ≈ ω (b_mot/c_ref − T/2)`, so at
//! 1 kHz with `J_mot = 0.004`, `b_mot = 0.0135`, `k_tb = 0.5`,
//! `k_ref = 0.2` the `g` term alone biases `b_mot` by −1 % and, through
//! `R`, `J_mot` by `−k_ref k_tb T²/(12 J_mot²)` = −0.05 %; neglecting `a`
//! costs another ~1.5 % of `b_mot` (measured on simulated data, where the
//! corrected model leaves no bias).

use nalgebra::Complex;

use sbw_core::params::PlantParams;

use super::SysIdError;

/// How the input sequence relates to the continuous input of the plant.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum InputHold {
    /// The input is a continuous signal sampled at the same instants as the
    /// output (a measured `M_tb`): `Z = 1`.
    Sampled,
    /// The input is a command held for one period (zero-order hold) after
    /// `delay_samples` periods of transport delay:
    /// `Z = e^{−jωT(d + ½)} sin(ωT/2)/(ωT/2)`.
    Zoh {
        /// Transport delay `d` in periods.
        delay_samples: u32,
    },
}

impl InputHold {
    /// The factor `Z(ω)` at `omega` rad/s for sample time `ts` \[s\].
    #[must_use]
    pub fn factor(self, omega: f64, ts: f64) -> Complex<f64> {
        match self {
            InputHold::Sampled => Complex::new(1.0, 0.0),
            InputHold::Zoh { delay_samples } => {
                let x = omega * ts / 2.0;
                let sinc = if x.abs() < 1e-8 {
                    1.0 - x * x / 6.0
                } else {
                    libm::sin(x) / x
                };
                let ph = -omega * ts * (f64::from(delay_samples) + 0.5);
                Complex::new(libm::cos(ph), libm::sin(ph)) * sinc
            }
        }
    }
}

/// Wheel-side parameters of the hands-off plant, known independently
/// (data sheet, a separate test), for [`Test::MotorWithWheel`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WheelSide {
    /// Steering-wheel inertia J_s \[kg m²\].
    pub j_s: f64,
    /// Steering viscous damping b_s \[Nms/rad\].
    pub b_s: f64,
    /// Torsion-bar stiffness c_tb \[Nm/rad\].
    pub c_tb: f64,
    /// Torsion-bar damping k_tb \[Nms/rad\].
    pub k_tb: f64,
}

impl WheelSide {
    /// The wheel side of a plant parameter set.
    #[must_use]
    pub fn from_plant(p: &PlantParams) -> Self {
        WheelSide {
            j_s: p.j_s,
            b_s: p.b_s,
            c_tb: p.c_tb,
            k_tb: p.k_tb,
        }
    }

    /// `Q(s) = K Z_s / (Z_s + K)`, `K = k_tb s + c_tb`, `Z_s = J_s s² + b_s s`.
    #[must_use]
    pub fn q(&self, s: Complex<f64>) -> Complex<f64> {
        let k = s * self.k_tb + self.c_tb;
        let zs = s * s * self.j_s + s * self.b_s;
        k * zs / (zs + k)
    }

    /// The undamped torsion-mode frequency \[Hz\] of the hands-off plant for a
    /// motor inertia `j_mot`: `√(c_tb (1/J_s + 1/J_mot)) / 2π`.
    #[must_use]
    pub fn torsion_mode_hz(&self, j_mot: f64) -> f64 {
        libm::sqrt(self.c_tb * (1.0 / self.j_s + 1.0 / j_mot)) / (2.0 * core::f64::consts::PI)
    }

    fn validate(&self) -> Result<(), SysIdError> {
        let ok =
            |v: f64, positive: bool| v.is_finite() && if positive { v > 0.0 } else { v >= 0.0 };
        if !(ok(self.j_s, true)
            && ok(self.b_s, false)
            && ok(self.c_tb, true)
            && ok(self.k_tb, false))
        {
            return Err(SysIdError::InvalidOption {
                field: "wheel",
                reason: "needs finite J_s > 0, c_tb > 0, b_s >= 0, k_tb >= 0",
            });
        }
        Ok(())
    }
}

/// The highest frequency \[Hz\] at which the paper's lumped form of test (c)
/// errs by at most `eps` (relative) in the inertia and in the damping, for
/// expected (or smallest plausible) totals `j_total = J_mot + J_s`,
/// `b_total = b_mot + b_s`. From `Q ≈ Z_s − Z_s²/K` (module docs) the
/// apparent inertia and damping grow as
///
/// ```text
/// ε_J(ω) = J_s² ω² / (c_tb J_total),    ε_b(ω) = 2 J_s b_s ω² / (c_tb b_total)
/// ```
///
/// so `f_max = min(√(ε c_tb J_total) / J_s, √(ε c_tb b_total / (2 J_s b_s))) / 2π`
/// (the damping bound only when `b_s > 0`).
#[must_use]
pub fn lumped_band_limit(wheel: &WheelSide, j_total: f64, b_total: f64, eps: f64) -> f64 {
    let w_j = libm::sqrt(eps * wheel.c_tb * j_total) / wheel.j_s;
    let w_b = if wheel.b_s > 0.0 {
        libm::sqrt(eps * wheel.c_tb * b_total / (2.0 * wheel.j_s * wheel.b_s))
    } else {
        f64::INFINITY
    };
    w_j.min(w_b) / (2.0 * core::f64::consts::PI)
}

/// How the reference law of test (b) obtained the motor rate (module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Rate {
    /// The drive's instantaneous rate `ω_mot(kT)` sampled with the angle.
    #[default]
    Instantaneous,
    /// The backward difference `(θ_mot[k] − θ_mot[k−1]) / T`.
    BackwardDifference,
}

/// The known reference law of test (b), `M_mot = c_ref θ_mot + k_ref ω_mot`,
/// and what the sampled-data model of (6) needs to know about the rig.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReferenceLaw {
    /// Reference stiffness c_ref \[Nm/rad\] (≥ 0; c_ref or k_ref > 0).
    pub c_ref: f64,
    /// Reference damping k_ref \[Nms/rad\] (≥ 0).
    pub k_ref: f64,
    /// How the law obtained `ω_mot`.
    pub rate: Rate,
    /// Torsion-bar damping k_tb \[Nms/rad\] of the torque sensor, for the
    /// sampled-sensor term `g` (module docs); 0 neglects it.
    pub k_tb: f64,
}

impl ReferenceLaw {
    /// The law with the drive's instantaneous rate, bar damping neglected.
    #[must_use]
    pub const fn new(c_ref: f64, k_ref: f64) -> Self {
        ReferenceLaw {
            c_ref,
            k_ref,
            rate: Rate::Instantaneous,
            k_tb: 0.0,
        }
    }

    /// The same law with the rate obtained as `rate`.
    #[must_use]
    pub const fn with_rate(mut self, rate: Rate) -> Self {
        self.rate = rate;
        self
    }

    /// The same law with the torque sensor's bar damping `k_tb` modelled.
    #[must_use]
    pub const fn with_bar_damping(mut self, k_tb: f64) -> Self {
        self.k_tb = k_tb;
        self
    }
}

/// The identification test, i.e. which input/output pair and model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Test {
    /// (a) passive, `M_mot = 0`, driver excitation: `θ_mot / M_tb = 1/(J s² + b s)` (5).
    /// Identifies `J_mot`, `b_mot`.
    Passive,
    /// (b) known reference `M_mot = c_ref θ_mot + k_ref ω_mot`, driver
    /// excitation: `M_tb / M_mot = 1 + (J s² + b s)/(k_ref s + c_ref)` (6).
    /// Identifies `J_mot`, `b_mot`.
    Reference(ReferenceLaw),
    /// (c) hands-off motor excitation in the paper's form
    /// `θ_mot / M_mot = −1/(J s² + b s)`. Valid well below the torsion mode,
    /// where it identifies **`J = J_mot + J_s`, `b = b_mot + b_s`** (module
    /// docs).
    MotorLumped,
    /// (c) hands-off motor excitation with the wheel side known:
    /// `θ_mot / M_mot = −1/(J s² + b s + Q(s))`. Identifies `J_mot`, `b_mot`.
    MotorWithWheel(WheelSide),
}

/// A test and the timing of its input.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Model {
    /// Which test.
    pub test: Test,
    /// How the input sequence was produced.
    pub hold: InputHold,
}

/// Per-bin constants of a model: `s = jω`, the hold factor, the
/// test-specific `R` (reference) or `Q(s)` (wheel) and the sampled-data
/// terms `a`, `g` of the reference test.
#[derive(Clone, Copy, Debug)]
pub(crate) struct BinCtx {
    pub s: Complex<f64>,
    pub z: Complex<f64>,
    pub aux: Complex<f64>,
    pub a: Complex<f64>,
    pub g: Complex<f64>,
}

/// `S(ω)` of the sampled reference law (module docs) for a held input with
/// `delay` periods of transport delay.
fn rate_alias(omega: f64, ts: f64, delay: u32) -> Complex<f64> {
    let x = omega * ts / 2.0;
    let core = if x.abs() < 1e-3 {
        x / 3.0 + x * x * x / 90.0
    } else {
        let sx = libm::sin(x);
        1.0 / sx - sx / (x * x)
    };
    let ph = -omega * ts * (f64::from(delay) + 0.5);
    Complex::new(libm::cos(ph), libm::sin(ph)) * (ts / 2.0 * core)
}

impl Model {
    /// Test (a): input `M_tb` (sampled), output `θ_mot`.
    #[must_use]
    pub const fn passive() -> Self {
        Model {
            test: Test::Passive,
            hold: InputHold::Sampled,
        }
    }

    /// Test (b): input the commanded `M_mot` (held, no extra delay), output
    /// `M_tb`; the law used the drive's instantaneous rate, the bar damping
    /// is neglected ([`ReferenceLaw::new`]).
    #[must_use]
    pub const fn reference(c_ref: f64, k_ref: f64) -> Self {
        Self::reference_law(ReferenceLaw::new(c_ref, k_ref))
    }

    /// Test (b) with a fully specified law.
    #[must_use]
    pub const fn reference_law(law: ReferenceLaw) -> Self {
        Model {
            test: Test::Reference(law),
            hold: InputHold::Zoh { delay_samples: 0 },
        }
    }

    /// Test (c) in the paper's lumped form: input the commanded `M_mot`
    /// (held), output `θ_mot`. Fits `J_mot + J_s`, `b_mot + b_s`.
    #[must_use]
    pub const fn motor() -> Self {
        Model {
            test: Test::MotorLumped,
            hold: InputHold::Zoh { delay_samples: 0 },
        }
    }

    /// Test (c) with the wheel side known: fits `J_mot`, `b_mot`.
    #[must_use]
    pub const fn motor_with_wheel(wheel: WheelSide) -> Self {
        Model {
            test: Test::MotorWithWheel(wheel),
            hold: InputHold::Zoh { delay_samples: 0 },
        }
    }

    /// The same test with input timing `hold`.
    #[must_use]
    pub const fn with_hold(mut self, hold: InputHold) -> Self {
        self.hold = hold;
        self
    }

    /// Check the model's known parameters.
    pub fn validate(&self) -> Result<(), SysIdError> {
        match self.test {
            Test::Reference(ReferenceLaw {
                c_ref, k_ref, k_tb, ..
            }) => {
                let ok = |v: f64| v.is_finite() && v >= 0.0;
                if !(ok(c_ref) && ok(k_ref) && ok(k_tb)) || (c_ref == 0.0 && k_ref == 0.0) {
                    return Err(SysIdError::InvalidOption {
                        field: "c_ref/k_ref/k_tb",
                        reason:
                            "need finite c_ref, k_ref, k_tb >= 0, c_ref and k_ref not both zero",
                    });
                }
                Ok(())
            }
            Test::MotorWithWheel(w) => w.validate(),
            Test::Passive | Test::MotorLumped => Ok(()),
        }
    }

    pub(crate) fn ctx(&self, omega: f64, ts: f64) -> BinCtx {
        let s = Complex::new(0.0, omega);
        let zero = Complex::new(0.0, 0.0);
        let (aux, a, g) = match self.test {
            Test::Reference(law) => {
                // S(ω) exists only for a held input.
                let sa = match self.hold {
                    InputHold::Zoh { delay_samples } => rate_alias(omega, ts, delay_samples),
                    InputHold::Sampled => zero,
                };
                let j = Complex::new(0.0, 1.0);
                let g = -j * sa * law.k_tb;
                match law.rate {
                    Rate::Instantaneous => (s * law.k_ref + law.c_ref, j * sa * law.k_ref, g),
                    Rate::BackwardDifference => {
                        let ph = -omega * ts;
                        let zi = Complex::new(libm::cos(ph), libm::sin(ph));
                        let r = (Complex::new(1.0, 0.0) - zi) * (law.k_ref / ts) + law.c_ref;
                        (r, zero, g)
                    }
                }
            }
            Test::MotorWithWheel(w) => (w.q(s), zero, zero),
            Test::Passive | Test::MotorLumped => (zero, zero, zero),
        };
        BinCtx {
            s,
            z: self.hold.factor(omega, ts),
            aux,
            a,
            g,
        }
    }

    /// The model value `M` and its gradient `[∂M/∂J, ∂M/∂b]`.
    pub(crate) fn eval(&self, j: f64, b: f64, c: &BinCtx) -> (Complex<f64>, [Complex<f64>; 2]) {
        let (s, s2) = (c.s, c.s * c.s);
        let p = s2 * j + s * b;
        let chain = |m: Complex<f64>, dm_dp: Complex<f64>| (m, [dm_dp * s2, dm_dp * s]);
        match self.test {
            Test::Passive => chain(c.z / p, -c.z / (p * p)),
            Test::Reference(_) => {
                // M = Z + P_e / R + g / J with
                // P_e = P (1 − a/J) = J s² + b s − a s² − a (b/J) s.
                let a = c.a;
                let pe = p - a * s2 - a * s * (b / j);
                let d_j = (s2 + a * s * (b / (j * j))) / c.aux - c.g / (j * j);
                let d_b = (s - a * s / j) / c.aux;
                (c.z + pe / c.aux + c.g / j, [d_j, d_b])
            }
            Test::MotorLumped => chain(-c.z / p, c.z / (p * p)),
            Test::MotorWithWheel(_) => {
                let d = p + c.aux;
                chain(-c.z / d, c.z / (d * d))
            }
        }
    }

    /// The linearising target `T(H) = P = J s² + b s` and `|H · dT/dH|`,
    /// the factor that turns a relative error of `H` into an error of `T`.
    /// The reference test's small sampled-data terms depend on `1/J`; they
    /// are evaluated at `prev = (J, b)` of the previous iterate (ignored
    /// while `prev` has no positive `J`).
    pub(crate) fn target(
        &self,
        h: Complex<f64>,
        c: &BinCtx,
        prev: [f64; 2],
    ) -> (Complex<f64>, f64) {
        match self.test {
            Test::Passive => (c.z / h, (c.z / h).norm()),
            Test::Reference(_) => {
                let (gj, abj) = if prev[0] > 0.0 {
                    (c.g / prev[0], c.a * c.s * (prev[1] / prev[0]))
                } else {
                    (Complex::new(0.0, 0.0), Complex::new(0.0, 0.0))
                };
                (
                    (h - c.z - gj) * c.aux + c.a * c.s * c.s + abj,
                    (h * c.aux).norm(),
                )
            }
            Test::MotorLumped => (-c.z / h, (c.z / h).norm()),
            Test::MotorWithWheel(_) => (-c.z / h - c.aux, (c.z / h).norm()),
        }
    }

    /// The model's frequency response at `f_hz` for inertia `j` and damping
    /// `b`, with sample time `ts` for the hold factor.
    #[must_use]
    pub fn response(&self, j: f64, b: f64, f_hz: f64, ts: f64) -> Complex<f64> {
        let c = self.ctx(2.0 * core::f64::consts::PI * f_hz, ts);
        self.eval(j, b, &c).0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sbw_core::params::Params;
    use sbw_core::plant::{self, out};

    #[test]
    fn wheel_model_is_the_hands_off_plant_response() {
        // θ_mot/M_mot of the state-space plant equals −1/(P + Q).
        let p = Params::start();
        let ss = plant::hands_off(&p);
        let m =
            Model::motor_with_wheel(WheelSide::from_plant(&p.plant)).with_hold(InputHold::Sampled);
        for &f in &[0.3, 3.0, 30.0, 300.0] {
            let g = ss.freqresp(2.0 * core::f64::consts::PI * f).unwrap()[(out::THETA_MOT, 1)];
            let want = m.response(p.plant.j_mot, p.plant.b_mot, f, 1e-3);
            assert!((g - want).norm() < 1e-9 * want.norm(), "{f}: {g} vs {want}");
        }
    }

    #[test]
    fn lumped_form_is_total_inertia_below_the_torsion_mode() {
        let p = Params::start();
        let ss = plant::hands_off(&p);
        let lumped = Model::motor().with_hold(InputHold::Sampled);
        let (jt, bt) = (p.plant.j_mot + p.plant.j_s, p.plant.b_mot + p.plant.b_s);
        let w = WheelSide::from_plant(&p.plant);
        let fmax = lumped_band_limit(&w, jt, bt, 1e-3);
        let g = ss.freqresp(2.0 * core::f64::consts::PI * fmax).unwrap()[(out::THETA_MOT, 1)];
        let want = lumped.response(jt, bt, fmax, 1e-3);
        assert!(
            (g / want - 1.0).norm() < 2e-3,
            "{}",
            (g / want - 1.0).norm()
        );
        assert!(w.torsion_mode_hz(p.plant.j_mot) > 10.0 * fmax);
    }

    #[test]
    fn reference_model_is_eq6_and_targets_invert_models() {
        let m = Model::reference(12.0, 0.3).with_hold(InputHold::Sampled);
        let (j, b, f): (f64, f64, f64) = (0.004, 0.08, 5.0);
        let s = Complex::new(0.0, 2.0 * core::f64::consts::PI * f);
        let want = Complex::new(1.0, 0.0) + (s * s * j + s * b) / (s * 0.3 + 12.0);
        assert!((m.response(j, b, f, 1e-3) - want).norm() < 1e-14);
        let wheel = WheelSide::from_plant(&Params::start().plant);
        let law = ReferenceLaw::new(12.0, 0.3).with_bar_damping(0.5);
        for m in [
            Model::passive(),
            Model::reference(12.0, 0.3),
            Model::reference_law(law),
            Model::reference_law(law.with_rate(Rate::BackwardDifference)),
            Model::reference_law(law).with_hold(InputHold::Zoh { delay_samples: 1 }),
            Model::motor(),
            Model::motor_with_wheel(wheel),
        ] {
            let c = m.ctx(2.0 * core::f64::consts::PI * f, 1e-3);
            let p = c.s * c.s * j + c.s * b;
            let (h, grad) = m.eval(j, b, &c);
            let (t, _) = m.target(h, &c, [j, b]);
            assert!((t - p).norm() <= 1e-12 * p.norm(), "{m:?}");
            // The gradient against central differences.
            for (k, g) in grad.iter().enumerate() {
                let hstep = 1e-6 * if k == 0 { j } else { b };
                let (jp, bp) = if k == 0 {
                    (j + hstep, b)
                } else {
                    (j, b + hstep)
                };
                let (jm, bm) = if k == 0 {
                    (j - hstep, b)
                } else {
                    (j, b - hstep)
                };
                let fd = (m.eval(jp, bp, &c).0 - m.eval(jm, bm, &c).0) / (2.0 * hstep);
                assert!(
                    (fd - g).norm() <= 1e-6 * g.norm(),
                    "{m:?} d{k}: {fd} vs {g}"
                );
            }
        }
    }

    #[test]
    fn zoh_factor_is_half_a_sample_of_delay() {
        let z = InputHold::Zoh { delay_samples: 1 }.factor(100.0, 1e-3);
        assert!((z.arg() + 0.15).abs() < 1e-12);
        assert!((z.norm() - (0.05f64.sin() / 0.05)).abs() < 1e-15);
        assert_eq!(
            InputHold::Sampled.factor(100.0, 1e-3),
            Complex::new(1.0, 0.0)
        );
    }
}
