//! The 2-DOF force-feedback plant, eqs. (1)–(4), as exact continuous state
//! space and as a discrete, allocation-free stepper (SPEC §2).
//!
//! State `x = [θ_s, ω_s, θ_mot, ω_mot]`. With the torsion-bar torque
//! `M_tb = c_tb (θ_s − θ_mot) + k_tb (ω_s − ω_mot)` (3):
//!
//! ```text
//! ω̇_s   = ( M_ext − b_s ω_s − M_tb ) / J_w          (1) with J_arm rigidly on the wheel
//! ω̇_mot = ( M_tb − b_mot ω_mot − M_mot ) / J_mot    (2): M_mot enters with a minus sign
//! ```
//!
//! | [`Config`] | `J_w` | inputs `u` | outputs `y` |
//! |---|---|---|---|
//! | `HandsOff` | `J_s` | `[M_ext, M_mot]` | `[M_tb, θ_mot, ω_mot, θ_s, ω_s]` |
//! | `Rigid` | `J_s + J_arm` | `[M_arm, M_mot]` | `[M_tb, θ_mot, ω_mot, θ_s, ω_s]` |
//! | `Impedance` | `J_s + J_arm` | `[θ_s,req, ω_s,req, M_mot]` | `[M_tb, θ_mot, ω_mot, θ_s, ω_s, M_arm]` |
//!
//! In `Impedance` the arm torque is eq. (4),
//! `M_arm = k_arm (ω_s,req − ω_s) + c_arm (θ_s,req − θ_s)`, which adds
//! `−c_arm/J_w` and `−k_arm/J_w` to the `ω_s` row of `A`.
//!
//! For simulation the plant is discretised by exact ZOH; a controller period
//! is split into `N` sub-steps ([`OversampledPlant`]) so the motor torque is
//! held for the whole period, as a real drive holds it, while the driver's
//! inputs (which are not held) are sampled `N` times per period.

use core::fmt;
use core::str::FromStr;

use nalgebra::{SMatrix, SVector};

use crate::discretize::C2dError;
use crate::params::Params;
use crate::statespace::{DiscreteStateSpace, StateSpace};
use crate::Real;

/// Output indices, shared by every configuration (`M_ARM` only in
/// `Impedance`).
pub mod out {
    /// Torsion-bar torque M_tb \[Nm\].
    pub const M_TB: usize = 0;
    /// Motor angle θ_mot \[rad\].
    pub const THETA_MOT: usize = 1;
    /// Motor rate ω_mot \[rad/s\].
    pub const OMEGA_MOT: usize = 2;
    /// Wheel angle θ_s \[rad\].
    pub const THETA_S: usize = 3;
    /// Wheel rate ω_s \[rad/s\].
    pub const OMEGA_S: usize = 4;
    /// Arm torque M_arm \[Nm\] (eq. 4; `Impedance` only).
    pub const M_ARM: usize = 5;
}

/// Number of plant states.
pub const N_STATES: usize = 4;

/// The three plant configurations of SPEC §2.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Config {
    /// Hands off: wheel inertia alone; `M_ext` is an external wheel torque.
    HandsOff,
    /// Hands on, arm inertia rigidly on the wheel, `M_arm` exogenous (the
    /// worst case used for design).
    Rigid,
    /// Hands on with the arm impedance (4) driven by `θ_s,req`, `ω_s,req`.
    Impedance,
}

impl Config {
    /// All configurations.
    pub const ALL: [Config; 3] = [Config::HandsOff, Config::Rigid, Config::Impedance];

    /// The snake_case name used in files and the Python API.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Config::HandsOff => "hands_off",
            Config::Rigid => "rigid",
            Config::Impedance => "impedance",
        }
    }

    /// Number of inputs (2, 2, 3).
    #[must_use]
    pub const fn n_inputs(self) -> usize {
        match self {
            Config::Impedance => 3,
            _ => 2,
        }
    }

    /// Number of outputs (5, 5, 6).
    #[must_use]
    pub const fn n_outputs(self) -> usize {
        match self {
            Config::Impedance => 6,
            _ => 5,
        }
    }
}

impl fmt::Display for Config {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// An unknown configuration name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct UnknownConfig;

impl fmt::Display for UnknownConfig {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("unknown plant configuration (expected hands_off, rigid or impedance)")
    }
}

#[cfg(feature = "std")]
impl std::error::Error for UnknownConfig {}

impl FromStr for Config {
    type Err = UnknownConfig;
    /// Accepts `hands_off` / `hands-off`, `rigid`, `impedance`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "hands_off" | "hands-off" => Ok(Config::HandsOff),
            "rigid" => Ok(Config::Rigid),
            "impedance" => Ok(Config::Impedance),
            _ => Err(UnknownConfig),
        }
    }
}

/// `A` of (1)–(3) for wheel-side inertia `j_w`, without the arm impedance.
fn a_matrix(p: &Params, j_w: f64) -> SMatrix<f64, 4, 4> {
    let pl = &p.plant;
    let (c, k) = (pl.c_tb, pl.k_tb);
    let jm = pl.j_mot;
    #[rustfmt::skip]
    let a = SMatrix::<f64, 4, 4>::new(
        0.0,       1.0,                 0.0,      0.0,
        -c / j_w,  -(pl.b_s + k) / j_w, c / j_w,  k / j_w,
        0.0,       0.0,                 0.0,      1.0,
        c / jm,    k / jm,              -c / jm,  -(pl.b_mot + k) / jm,
    );
    a
}

/// The five common outputs `[M_tb, θ_mot, ω_mot, θ_s, ω_s]`.
fn c_rows(p: &Params) -> SMatrix<f64, 5, 4> {
    let (c, k) = (p.plant.c_tb, p.plant.k_tb);
    #[rustfmt::skip]
    let m = SMatrix::<f64, 5, 4>::new(
        c,   k,   -c,  -k,   // M_tb (3)
        0.0, 0.0, 1.0, 0.0,  // θ_mot
        0.0, 0.0, 0.0, 1.0,  // ω_mot
        1.0, 0.0, 0.0, 0.0,  // θ_s
        0.0, 1.0, 0.0, 0.0,  // ω_s
    );
    m
}

fn two_input(p: &Params, j_w: f64) -> StateSpace<4, 2, 5> {
    let mut b = SMatrix::<f64, 4, 2>::zeros();
    b[(1, 0)] = 1.0 / j_w; // M_ext / M_arm drives the wheel
    b[(3, 1)] = -1.0 / p.plant.j_mot; // −M_mot on the motor side (2)
    StateSpace {
        a: a_matrix(p, j_w),
        b,
        c: c_rows(p),
        d: SMatrix::zeros(),
    }
}

/// Hands-off plant, inputs `[M_ext, M_mot]`.
#[must_use]
pub fn hands_off(p: &Params) -> StateSpace<4, 2, 5> {
    two_input(p, p.j_w(false))
}

/// Hands-on plant with the arm inertia rigidly on the wheel, inputs
/// `[M_arm, M_mot]`.
#[must_use]
pub fn rigid(p: &Params) -> StateSpace<4, 2, 5> {
    two_input(p, p.j_w(true))
}

/// Hands-on plant with the arm impedance (4), inputs
/// `[θ_s,req, ω_s,req, M_mot]`, outputs with `M_arm` appended.
#[must_use]
pub fn impedance(p: &Params) -> StateSpace<4, 3, 6> {
    let j_w = p.j_w(true);
    let (ca, ka) = (p.arm.c_arm, p.arm.k_arm);
    let mut a = a_matrix(p, j_w);
    a[(1, 0)] -= ca / j_w;
    a[(1, 1)] -= ka / j_w;
    let mut b = SMatrix::<f64, 4, 3>::zeros();
    b[(1, 0)] = ca / j_w;
    b[(1, 1)] = ka / j_w;
    b[(3, 2)] = -1.0 / p.plant.j_mot;
    let c5 = c_rows(p);
    let mut c = SMatrix::<f64, 6, 4>::zeros();
    c.fixed_rows_mut::<5>(0).copy_from(&c5);
    c[(out::M_ARM, 0)] = -ca;
    c[(out::M_ARM, 1)] = -ka;
    let mut d = SMatrix::<f64, 6, 3>::zeros();
    d[(out::M_ARM, 0)] = ca;
    d[(out::M_ARM, 1)] = ka;
    StateSpace { a, b, c, d }
}

/// A discrete plant with its state, stepped allocation-free in `T`.
#[derive(Clone, Copy, Debug)]
pub struct DiscretePlant<T: Real, const M: usize, const P: usize> {
    /// The discrete model.
    pub model: DiscreteStateSpace<T, N_STATES, M, P>,
    /// The state `[θ_s, ω_s, θ_mot, ω_mot]`.
    pub x: SVector<T, N_STATES>,
}

impl<T: Real, const M: usize, const P: usize> DiscretePlant<T, M, P> {
    /// Wrap a discrete model, at rest.
    #[must_use]
    pub fn new(model: DiscreteStateSpace<T, N_STATES, M, P>) -> Self {
        DiscretePlant {
            model,
            x: SVector::zeros(),
        }
    }

    /// Return `y[k] = C x[k] + D u[k]` and advance the state by one step.
    #[inline]
    pub fn step(&mut self, u: &[T; M]) -> [T; P] {
        let u = SVector::<T, M>::from_column_slice(u);
        let y = self.model.step(&mut self.x, &u);
        y.into()
    }

    /// Advance the state by one step without forming the output:
    /// `x ← A x + B u`, the same arithmetic as the state update of
    /// [`DiscretePlant::step`] (bit-identical), for sub-steps whose output
    /// nobody reads.
    #[inline]
    pub fn advance(&mut self, u: &[T; M]) {
        let u = SVector::<T, M>::from_column_slice(u);
        self.x = self.model.a * self.x + self.model.b * u;
    }

    /// Back to rest.
    pub fn reset(&mut self) {
        self.x = SVector::zeros();
    }
}

impl<T: Real> DiscretePlant<T, 2, 5> {
    /// Hands-off plant by exact ZOH at `dt`.
    pub fn hands_off_zoh(p: &Params, dt: f64) -> Result<Self, C2dError> {
        Ok(Self::new(hands_off(p).zoh(dt)?.cast()))
    }
    /// Rigid hands-on plant by exact ZOH at `dt`.
    pub fn rigid_zoh(p: &Params, dt: f64) -> Result<Self, C2dError> {
        Ok(Self::new(rigid(p).zoh(dt)?.cast()))
    }
}

impl<T: Real> DiscretePlant<T, 3, 6> {
    /// Impedance hands-on plant by exact ZOH at `dt`.
    pub fn impedance_zoh(p: &Params, dt: f64) -> Result<Self, C2dError> {
        Ok(Self::new(impedance(p).zoh(dt)?.cast()))
    }
}

/// Most sub-steps per period for which [`OversampledPlant`] keeps the
/// per-sub-step input maps `A^(n−1−i) B` (the default world runs 10).
pub const PERIOD_MAP_SUBSTEPS: usize = 16;

/// A plant stepped `n` ZOH sub-steps per controller period.
///
/// The sub-step model is the exact ZOH at `T_s / n`; holding an input for
/// `n` sub-steps is then exactly the ZOH at `T_s` (the semigroup property),
/// so oversampling costs no accuracy for held inputs and lets inputs that are
/// *not* held (the driver's) change within the period.
///
/// A period is not stepped sub-step by sub-step: by linearity,
///
/// ```text
/// x[n] = A^n x[0] + Σ_{i<n} A^(n−1−i) B u[i]
/// ```
///
/// so the period map `Φ = A^n`, the held-input map `Γ = Σ_i A^(n−1−i) B` and
/// (for `n ≤` [`PERIOD_MAP_SUBSTEPS`]) each sub-step's input map
/// `Γ_i = A^(n−1−i) B` are formed once, in `f64`, when the plant is built.
/// A period then costs one `N×N` and `n` `N×M` products instead of `n` of
/// each (`N = 4`): 136 instead of 280 multiply-adds for the impedance plant
/// at 10 sub-steps, 28 for a held input. Above [`PERIOD_MAP_SUBSTEPS`] the
/// sub-steps are stepped one by one ([`OversampledPlant::step_substeps`],
/// which is also the independent realisation the tests compare with: the two
/// agree to rounding, 1.3e-13 relative at 16 sub-steps, 6e-14 at 10).
///
/// ```
/// use sbw_core::params::Params;
/// use sbw_core::plant::{self, OversampledPlant};
/// let p = Params::start();
/// let ss = plant::impedance(&p);
/// let mut a = OversampledPlant::<f64, 3, 6>::new(&ss, p.ts, 10).unwrap();
/// let mut b = a;
/// let u = |i: u32| [1e-3 * f64::from(i), 0.0, 0.5];
/// a.step_with(u);
/// b.step_substeps(u);
/// let (xa, xb) = (a.x(), b.x());
/// for k in 0..4 {
///     assert!((xa[k] - xb[k]).abs() <= 1e-13 * xb[k].abs().max(1e-9));
/// }
/// ```
#[derive(Clone, Copy, Debug)]
pub struct OversampledPlant<T: Real, const M: usize, const P: usize> {
    /// The sub-step plant.
    plant: DiscretePlant<T, M, P>,
    /// Sub-steps per period (≥ 1).
    n: u32,
    /// `Φ = A^n`.
    phi: SMatrix<T, N_STATES, N_STATES>,
    /// `Γ = Σ_{i<n} A^(n−1−i) B`: the map of an input held for the period.
    gamma: SMatrix<T, N_STATES, M>,
    /// `Γ_i = A^(n−1−i) B` for `i < n` when `n ≤ PERIOD_MAP_SUBSTEPS`.
    gamma_i: [SMatrix<T, N_STATES, M>; PERIOD_MAP_SUBSTEPS],
}

/// Oversampling must be at least one sub-step per period.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ZeroSubsteps;

impl<T: Real, const M: usize, const P: usize> OversampledPlant<T, M, P> {
    /// Discretise `ss` by ZOH at `ts / n` and form the period maps.
    pub fn new(ss: &StateSpace<N_STATES, M, P>, ts: f64, n: u32) -> Result<Self, C2dError> {
        if n == 0 {
            return Err(C2dError::BadStep);
        }
        let model = ss.zoh(ts / f64::from(n))?;
        // Γ_i = A^(n−1−i) B from the last sub-step backwards: Γ_(n−1) = B,
        // Γ_(i−1) = A Γ_i; Φ = A^n. At most `n ≤ 1000` products, once.
        let mut gamma_i = [SMatrix::<f64, N_STATES, M>::zeros(); PERIOD_MAP_SUBSTEPS];
        let mut g = model.b;
        let mut gamma = SMatrix::<f64, N_STATES, M>::zeros();
        let mut phi = SMatrix::<f64, N_STATES, N_STATES>::identity();
        for i in (0..n as usize).rev() {
            if i < PERIOD_MAP_SUBSTEPS {
                gamma_i[i] = g;
            }
            gamma += g;
            g = model.a * g;
            phi = model.a * phi;
        }
        Ok(OversampledPlant {
            plant: DiscretePlant::new(model.cast()),
            n,
            phi: phi.map(T::of),
            gamma: gamma.map(T::of),
            gamma_i: gamma_i.map(|m| m.map(T::of)),
        })
    }

    /// Sub-steps per period.
    #[must_use]
    pub fn substeps(&self) -> u32 {
        self.n
    }

    /// The sub-step model (ZOH at `T_s / n`).
    #[must_use]
    pub fn model(&self) -> &DiscreteStateSpace<T, N_STATES, M, P> {
        &self.plant.model
    }

    /// The state `[θ_s, ω_s, θ_mot, ω_mot]`.
    #[must_use]
    pub fn x(&self) -> SVector<T, N_STATES> {
        self.plant.x
    }

    /// Set the state.
    pub fn set_x(&mut self, x: SVector<T, N_STATES>) {
        self.plant.x = x;
    }

    /// `C x + D u`: the output now for the input `u`.
    #[inline]
    fn output(&self, u: &SVector<T, M>) -> [T; P] {
        (self.plant.model.c * self.plant.x + self.plant.model.d * u).into()
    }

    /// One controller period with the input held: returns the output at the
    /// start of the period (what a sensor sampled at `k T_s` reads).
    /// `x ← Φ x + Γ u`.
    #[inline]
    pub fn step_held(&mut self, u: &[T; M]) -> [T; P] {
        let u = SVector::<T, M>::from_column_slice(u);
        let y = self.output(&u);
        self.plant.x = self.phi * self.plant.x + self.gamma * u;
        y
    }

    /// One controller period with the input of sub-step `i` given by
    /// `input(i)` (`i = 0..n`, called in order, once each); returns the
    /// output at the start of the period. `x ← Φ x + Σ_i Γ_i u[i]` when
    /// `n ≤` [`PERIOD_MAP_SUBSTEPS`], sub-step by sub-step above.
    #[inline]
    pub fn step_with(&mut self, input: impl FnMut(u32) -> [T; M]) -> [T; P] {
        let x0 = self.plant.x;
        let u0 = SVector::<T, M>::from(self.advance_with(input));
        (self.plant.model.c * x0 + self.plant.model.d * u0).into()
    }

    /// [`OversampledPlant::step_with`] without forming the output (for a
    /// caller that needs one output row, or none); returns `u[0]`.
    #[inline]
    pub fn advance_with(&mut self, mut input: impl FnMut(u32) -> [T; M]) -> [T; M] {
        let n = self.n as usize;
        let first = input(0);
        let u0 = SVector::<T, M>::from_column_slice(&first);
        if n > PERIOD_MAP_SUBSTEPS {
            self.plant.advance(&first);
            for i in 1..self.n {
                self.plant.advance(&input(i));
            }
            return first;
        }
        let mut x = self.phi * self.plant.x;
        x.gemv(T::one(), &self.gamma_i[0], &u0, T::one());
        // `n ≤ PERIOD_MAP_SUBSTEPS`: a bounded loop over fixed storage.
        for (i, g) in (1..n as u32).zip(&self.gamma_i[1..]) {
            let u = SVector::<T, M>::from(input(i));
            x.gemv(T::one(), g, &u, T::one());
        }
        self.plant.x = x;
        first
    }

    /// [`OversampledPlant::step_with`] stepped sub-step by sub-step
    /// (`x ← A x + B u[i]`, `n` times): the realisation used above
    /// [`PERIOD_MAP_SUBSTEPS`] and the reference the period map is tested
    /// against.
    #[inline]
    pub fn step_substeps(&mut self, mut input: impl FnMut(u32) -> [T; M]) -> [T; P] {
        let y = self.plant.step(&input(0));
        for i in 1..self.n {
            self.plant.advance(&input(i));
        }
        y
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The period map against the sub-step realisation: every
    /// configuration, sub-step counts up to [`PERIOD_MAP_SUBSTEPS`], 10⁴
    /// periods from random states with inputs that change at every
    /// sub-step; and the held-input map against holding the input through
    /// the sub-steps.
    #[test]
    fn period_map_matches_the_substeps() {
        fn check<const M: usize, const P: usize>(ss: &StateSpace<N_STATES, M, P>, n: u32) {
            let p = Params::start();
            let mut a = OversampledPlant::<f64, M, P>::new(ss, p.ts, n).unwrap();
            let mut s = 0x2545_F491_4F6C_DD1D_u64;
            let mut rnd = move || {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
            };
            let (mut worst, mut worst_held) = (0.0_f64, 0.0_f64);
            for _ in 0..10_000 {
                let x0 = SVector::<f64, N_STATES>::from_fn(|_, _| rnd());
                let mut u = [[0.0; M]; PERIOD_MAP_SUBSTEPS];
                for row in u.iter_mut() {
                    for v in row.iter_mut() {
                        *v = rnd();
                    }
                }
                a.set_x(x0);
                let (mut b, mut h, mut hb) = (a, a, a);
                let ya = a.step_with(|i| u[i as usize]);
                let yb = b.step_substeps(|i| u[i as usize]);
                assert_eq!(ya, yb, "the output at the period's start is C x + D u[0]");
                assert_eq!(h.step_held(&u[0]), hb.step_substeps(|_| u[0]));
                worst = worst.max((a.x() - b.x()).amax() / b.x().amax().max(1.0));
                worst_held = worst_held.max((h.x() - hb.x()).amax() / hb.x().amax().max(1.0));
            }
            // Both sides round: the sub-step chain once per sub-step.
            let bound = 3e-13;
            println!(
                "n = {n}, {P} outputs: per-sub-step inputs {worst:.1e}, held {worst_held:.1e}"
            );
            assert!(worst < bound, "n = {n}: period map vs sub-steps {worst:e}");
            assert!(
                worst_held < bound,
                "n = {n}: held map vs sub-steps {worst_held:e}"
            );
        }
        let p = Params::start();
        for n in [1, 2, 10, PERIOD_MAP_SUBSTEPS as u32] {
            check(&hands_off(&p), n);
            check(&rigid(&p), n);
            check(&impedance(&p), n);
        }
        // Above the stored maps the sub-steps are stepped one by one.
        let mut a = OversampledPlant::<f64, 3, 6>::new(&impedance(&p), p.ts, 40).unwrap();
        let mut b = a;
        a.step_with(|i| [f64::from(i), 0.0, 1.0]);
        b.step_substeps(|i| [f64::from(i), 0.0, 1.0]);
        assert_eq!(a.x(), b.x());
    }

    #[test]
    fn static_gains_match_the_physics() {
        // Hands-on rigid, M_arm = 0: a constant M_mot accelerates both
        // inertias; the torsion bar carries the share needed to accelerate the
        // wheel: M_tb → +M_mot J_w/(J_w + J_mot) (signs from (1), (2)).
        let p = Params::start();
        let dt = 1e-3;
        let jw = p.j_w(true);
        let mut y = [0.0; 5];
        // Damping removed for the closed form.
        let mut q = p;
        q.plant.b_s = 0.0;
        q.plant.b_mot = 0.0;
        let mut plant = DiscretePlant::<f64, 2, 5>::new(rigid(&q).zoh(dt).unwrap());
        for _ in 0..3000 {
            y = plant.step(&[0.0, 1.0]);
        }
        let want = jw / (jw + q.plant.j_mot);
        assert!(
            (y[out::M_TB] - want).abs() < 1e-3,
            "{} vs {want}",
            y[out::M_TB]
        );
    }

    #[test]
    fn holding_n_substeps_equals_one_zoh_period() {
        let p = Params::start();
        let ss = impedance(&p);
        let mut over = OversampledPlant::<f64, 3, 6>::new(&ss, p.ts, 10).unwrap();
        let mut once = DiscretePlant::<f64, 3, 6>::new(ss.zoh(p.ts).unwrap());
        for k in 0..500 {
            let u = [0.1 * (k as f64 * 0.01).sin(), 0.0, 0.5];
            let a = over.step_held(&u);
            let b = once.step(&u);
            for (x, y) in a.iter().zip(b) {
                // Ten sub-steps round ten times per period: ~1e-12 after 500 periods.
                assert!((x - y).abs() <= 1e-10 * (1.0 + y.abs()), "{x} vs {y}");
            }
        }
    }

    #[test]
    fn impedance_arm_torque_is_eq4() {
        let p = Params::start();
        let ss = impedance(&p);
        let x = SVector::<f64, 4>::new(0.1, 0.2, 0.05, -0.3);
        let u = SVector::<f64, 3>::new(0.3, 0.5, 0.0);
        let y = ss.c * x + ss.d * u;
        let want = p.arm.k_arm * (0.5 - 0.2) + p.arm.c_arm * (0.3 - 0.1);
        assert!((y[out::M_ARM] - want).abs() < 1e-12);
        let m_tb = p.plant.c_tb * (0.1 - 0.05) + p.plant.k_tb * (0.2 + 0.3);
        assert!((y[out::M_TB] - m_tb).abs() < 1e-12);
    }

    #[test]
    fn config_names_round_trip() {
        for c in Config::ALL {
            assert_eq!(c.name().parse::<Config>(), Ok(c));
        }
        assert_eq!("hands-off".parse::<Config>(), Ok(Config::HandsOff));
        assert!("arm".parse::<Config>().is_err());
    }
}
