//! Small dynamic-size state-space blocks and their interconnections, the
//! building material of every loop in this module.
//!
//! An [`Lti`] is `ẋ = A x + B u, y = C x + D u` (continuous, `dt = None`) or
//! `x[k+1] = A x[k] + B u[k], y[k] = C x[k] + D u[k]` (discrete at `dt`),
//! with `DMatrix` blocks: the loops have 4–12 states and are assembled once
//! per analysis, so dynamic sizes cost nothing that matters and keep the
//! interconnection code (series, parallel, append, feedback) in one place.
//!
//! Every interconnection keeps **all** states of its parts — no pole/zero
//! cancellation is ever made numerically — so the eigenvalues of a closed
//! interconnection are exactly those of the physical loop it stands for.
//! The only states left out are left out *structurally* by the builders in
//! [`super::blocks`] (an integrator with `K_i = 0`, the absolute angle of the
//! torque loop; each documented where it happens).
//!
//! Frequency responses come from [`sbw_core::freqresp::response`] (complex LU
//! of `(sI − A) X = B`), never from polynomial coefficients.

use nalgebra::{Complex, DMatrix};

use super::AnalysisError;
use sbw_core::freqresp;

/// A state-space model with dynamic dimensions (module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct Lti {
    /// State matrix `A` (`n × n`).
    pub a: DMatrix<f64>,
    /// Input matrix `B` (`n × m`).
    pub b: DMatrix<f64>,
    /// Output matrix `C` (`p × n`).
    pub c: DMatrix<f64>,
    /// Feed-through `D` (`p × m`).
    pub d: DMatrix<f64>,
    /// `None`: continuous time. `Some(T)`: discrete at sample time `T` \[s\].
    pub dt: Option<f64>,
}

impl Lti {
    /// Check shapes and finiteness.
    pub fn new(
        a: DMatrix<f64>,
        b: DMatrix<f64>,
        c: DMatrix<f64>,
        d: DMatrix<f64>,
        dt: Option<f64>,
    ) -> Result<Self, AnalysisError> {
        let n = a.nrows();
        if a.ncols() != n
            || b.nrows() != n
            || c.ncols() != n
            || d.nrows() != c.nrows()
            || d.ncols() != b.ncols()
        {
            return Err(AnalysisError::Shape);
        }
        if a.iter()
            .chain(b.iter())
            .chain(c.iter())
            .chain(d.iter())
            .any(|v| !v.is_finite())
        {
            return Err(AnalysisError::NonFinite);
        }
        if let Some(t) = dt {
            if !(t > 0.0) || !t.is_finite() {
                return Err(AnalysisError::NonFinite);
            }
        }
        Ok(Lti { a, b, c, d, dt })
    }

    /// A static gain matrix `y = K u` (no states).
    #[must_use]
    pub fn gain_matrix(k: DMatrix<f64>, dt: Option<f64>) -> Self {
        let (p, m) = k.shape();
        Lti {
            a: DMatrix::zeros(0, 0),
            b: DMatrix::zeros(0, m),
            c: DMatrix::zeros(p, 0),
            d: k,
            dt,
        }
    }

    /// A SISO static gain `y = k u`.
    #[must_use]
    pub fn gain(k: f64, dt: Option<f64>) -> Self {
        Self::gain_matrix(DMatrix::from_element(1, 1, k), dt)
    }

    /// A proper SISO rational function of degree ≤ 2,
    /// `(n2 x² + n1 x + n0) / (d2 x² + d1 x + d0)` (highest power first),
    /// in `x = s` (continuous) or `x = z` (discrete).
    ///
    /// Realisation: the controllable canonical form, with the second state
    /// scaled by `√(d0/d2)` when that is positive, so that both rows of `A`
    /// are of the size of the natural frequency (a plain companion form of
    /// `s² + 400 s + 40 000` mixes entries of 1 and 4·10⁴).
    pub fn quadratic(num: [f64; 3], den: [f64; 3], dt: Option<f64>) -> Result<Self, AnalysisError> {
        if num.iter().chain(den.iter()).any(|v| !v.is_finite()) {
            return Err(AnalysisError::NonFinite);
        }
        if den[0] != 0.0 {
            let (n2, n1, n0) = (num[0] / den[0], num[1] / den[0], num[2] / den[0]);
            let (d1, d0) = (den[1] / den[0], den[2] / den[0]);
            // y = n2 u + ((n1 − n2 d1) x + (n0 − n2 d0)) / (x² + d1 x + d0) u
            let (c1, c0) = (n1 - n2 * d1, n0 - n2 * d0);
            let w = if d0 > 0.0 { d0.sqrt() } else { 1.0 };
            let a = DMatrix::from_row_slice(2, 2, &[-d1, -d0 / w, w, 0.0]);
            let b = DMatrix::from_row_slice(2, 1, &[1.0, 0.0]);
            let c = DMatrix::from_row_slice(1, 2, &[c1, c0 / w]);
            let d = DMatrix::from_element(1, 1, n2);
            Lti::new(a, b, c, d, dt)
        } else if den[1] != 0.0 {
            if num[0] != 0.0 {
                return Err(AnalysisError::Improper);
            }
            let (n1, n0) = (num[1] / den[1], num[2] / den[1]);
            let d0 = den[2] / den[1];
            // y = n1 u + (n0 − n1 d0) / (x + d0) u
            Lti::new(
                DMatrix::from_element(1, 1, -d0),
                DMatrix::from_element(1, 1, 1.0),
                DMatrix::from_element(1, 1, n0 - n1 * d0),
                DMatrix::from_element(1, 1, n1),
                dt,
            )
        } else if den[2] != 0.0 {
            if num[0] != 0.0 || num[1] != 0.0 {
                return Err(AnalysisError::Improper);
            }
            Ok(Self::gain(num[2] / den[2], dt))
        } else {
            Err(AnalysisError::Improper)
        }
    }

    /// A discrete biquad `(b0 + b1 z⁻¹ + b2 z⁻²)/(1 + a1 z⁻¹ + a2 z⁻²)` at
    /// `dt` (the [`sbw_core::filter::BiquadCoeffs`] layout), i.e.
    /// `(b0 z² + b1 z + b2)/(z² + a1 z + a2)`.
    pub fn biquad(b: [f64; 3], a: [f64; 2], dt: f64) -> Result<Self, AnalysisError> {
        Self::quadratic(b, [1.0, a[0], a[1]], Some(dt))
    }

    /// Number of states.
    #[must_use]
    pub fn n_states(&self) -> usize {
        self.a.nrows()
    }

    /// Number of inputs.
    #[must_use]
    pub fn n_inputs(&self) -> usize {
        self.b.ncols()
    }

    /// Number of outputs.
    #[must_use]
    pub fn n_outputs(&self) -> usize {
        self.c.nrows()
    }

    /// `true` for a discrete model.
    #[must_use]
    pub fn is_discrete(&self) -> bool {
        self.dt.is_some()
    }

    fn same_domain(&self, other: &Lti) -> Result<(), AnalysisError> {
        match (self.dt, other.dt) {
            (None, None) => Ok(()),
            (Some(a), Some(b)) if a == b => Ok(()),
            _ => Err(AnalysisError::DomainMismatch),
        }
    }

    /// `next ∘ self`: the output of `self` drives the input of `next`.
    pub fn series(&self, next: &Lti) -> Result<Lti, AnalysisError> {
        self.same_domain(next)?;
        if self.n_outputs() != next.n_inputs() {
            return Err(AnalysisError::Shape);
        }
        let (n1, n2) = (self.n_states(), next.n_states());
        let n = n1 + n2;
        let mut a = DMatrix::zeros(n, n);
        a.view_mut((0, 0), (n1, n1)).copy_from(&self.a);
        a.view_mut((n1, n1), (n2, n2)).copy_from(&next.a);
        a.view_mut((n1, 0), (n2, n1))
            .copy_from(&(&next.b * &self.c));
        let mut b = DMatrix::zeros(n, self.n_inputs());
        b.view_mut((0, 0), (n1, self.n_inputs())).copy_from(&self.b);
        b.view_mut((n1, 0), (n2, self.n_inputs()))
            .copy_from(&(&next.b * &self.d));
        let mut c = DMatrix::zeros(next.n_outputs(), n);
        c.view_mut((0, 0), (next.n_outputs(), n1))
            .copy_from(&(&next.d * &self.c));
        c.view_mut((0, n1), (next.n_outputs(), n2))
            .copy_from(&next.c);
        let d = &next.d * &self.d;
        Lti::new(a, b, c, d, self.dt)
    }

    /// Block-diagonal stacking: inputs `[u_self; u_other]`, outputs
    /// `[y_self; y_other]`.
    pub fn append(&self, other: &Lti) -> Result<Lti, AnalysisError> {
        self.same_domain(other)?;
        let (n1, n2) = (self.n_states(), other.n_states());
        let (m1, m2) = (self.n_inputs(), other.n_inputs());
        let (p1, p2) = (self.n_outputs(), other.n_outputs());
        let mut a = DMatrix::zeros(n1 + n2, n1 + n2);
        a.view_mut((0, 0), (n1, n1)).copy_from(&self.a);
        a.view_mut((n1, n1), (n2, n2)).copy_from(&other.a);
        let mut b = DMatrix::zeros(n1 + n2, m1 + m2);
        b.view_mut((0, 0), (n1, m1)).copy_from(&self.b);
        b.view_mut((n1, m1), (n2, m2)).copy_from(&other.b);
        let mut c = DMatrix::zeros(p1 + p2, n1 + n2);
        c.view_mut((0, 0), (p1, n1)).copy_from(&self.c);
        c.view_mut((p1, n1), (p2, n2)).copy_from(&other.c);
        let mut d = DMatrix::zeros(p1 + p2, m1 + m2);
        d.view_mut((0, 0), (p1, m1)).copy_from(&self.d);
        d.view_mut((p1, m1), (p2, m2)).copy_from(&other.d);
        Lti::new(a, b, c, d, self.dt)
    }

    /// `self + other` (same input, outputs added; states of both kept).
    pub fn add(&self, other: &Lti) -> Result<Lti, AnalysisError> {
        if self.n_inputs() != other.n_inputs() || self.n_outputs() != other.n_outputs() {
            return Err(AnalysisError::Shape);
        }
        let m = self.n_inputs();
        let p = self.n_outputs();
        // [I; I] → blockdiag → [I, I]
        let split = Lti::gain_matrix(
            DMatrix::from_fn(2 * m, m, |i, j| if i % m == j { 1.0 } else { 0.0 }),
            self.dt,
        );
        let join = Lti::gain_matrix(
            DMatrix::from_fn(p, 2 * p, |i, j| if j % p == i { 1.0 } else { 0.0 }),
            self.dt,
        );
        split.series(&self.append(other)?)?.series(&join)
    }

    /// `k · self` (outputs scaled).
    #[must_use]
    pub fn scaled(&self, k: f64) -> Lti {
        Lti {
            a: self.a.clone(),
            b: self.b.clone(),
            c: &self.c * k,
            d: &self.d * k,
            dt: self.dt,
        }
    }

    /// The subsystem from the listed inputs to the listed outputs (all
    /// states kept).
    pub fn select(&self, outputs: &[usize], inputs: &[usize]) -> Result<Lti, AnalysisError> {
        if outputs.iter().any(|&i| i >= self.n_outputs())
            || inputs.iter().any(|&j| j >= self.n_inputs())
        {
            return Err(AnalysisError::Shape);
        }
        let n = self.n_states();
        let b = DMatrix::from_fn(n, inputs.len(), |i, j| self.b[(i, inputs[j])]);
        let c = DMatrix::from_fn(outputs.len(), n, |i, j| self.c[(outputs[i], j)]);
        let d = DMatrix::from_fn(outputs.len(), inputs.len(), |i, j| {
            self.d[(outputs[i], inputs[j])]
        });
        Lti::new(self.a.clone(), b, c, d, self.dt)
    }

    /// Unity negative feedback around a square system `L`:
    /// `T = (I + L)⁻¹ L`, the complementary sensitivity. Its state matrix
    /// `A − B (I + D)⁻¹ C` has the roots of `det(I + L) = 0` (plus any
    /// uncontrollable or unobservable modes of `L`) as eigenvalues.
    pub fn unity_feedback(&self) -> Result<Lti, AnalysisError> {
        let p = self.n_outputs();
        if self.n_inputs() != p {
            return Err(AnalysisError::Shape);
        }
        let ipd = DMatrix::<f64>::identity(p, p) + &self.d;
        let inv = ipd.try_inverse().ok_or(AnalysisError::IllPosed)?;
        let a = &self.a - &self.b * &inv * &self.c;
        let b = &self.b * &inv;
        let c = &inv * &self.c;
        let d = &inv * &self.d;
        Lti::new(a, b, c, d, self.dt)
    }

    /// Close a controller around a plant.
    ///
    /// `self` (the plant) has inputs `[w; u]` with `u` its **last**
    /// `k_out_u` inputs; the controller `k` reads the plant outputs listed
    /// in `measured` and its first `k_out_u` outputs drive `u`. The closed
    /// loop has input `w`, outputs `[y_plant; y_k_rest]` (all plant outputs,
    /// then the controller's remaining outputs), and states
    /// `[x_plant; x_k]`. Algebraic loops are solved exactly
    /// (`(I − D_ku D_yu)⁻¹`); a singular one is [`AnalysisError::IllPosed`].
    pub fn close_with(
        &self,
        k: &Lti,
        measured: &[usize],
        k_out_u: usize,
    ) -> Result<Lti, AnalysisError> {
        self.same_domain(k)?;
        let (np, nk) = (self.n_states(), k.n_states());
        let m_all = self.n_inputs();
        let p_all = self.n_outputs();
        if k_out_u > m_all
            || k.n_inputs() != measured.len()
            || k.n_outputs() < k_out_u
            || measured.iter().any(|&i| i >= p_all)
        {
            return Err(AnalysisError::Shape);
        }
        let mw = m_all - k_out_u;
        let nu = k_out_u;
        let ny = measured.len();
        let pk = k.n_outputs() - nu;
        // Plant blocks.
        let bw = self.b.columns(0, mw).into_owned();
        let bu = self.b.columns(mw, nu).into_owned();
        let dw = self.d.columns(0, mw).into_owned();
        let du = self.d.columns(mw, nu).into_owned();
        let sel = DMatrix::from_fn(ny, p_all, |i, j| if measured[i] == j { 1.0 } else { 0.0 });
        let cy = &sel * &self.c;
        let dyw = &sel * &dw;
        let dyu = &sel * &du;
        // Controller blocks.
        let cku = k.c.rows(0, nu).into_owned();
        let dku = k.d.rows(0, nu).into_owned();
        let cka = k.c.rows(nu, pk).into_owned();
        let dka = k.d.rows(nu, pk).into_owned();
        // u = M (Dku Cy x + Cku xk + Dku Dyw w)
        let m = (DMatrix::<f64>::identity(nu, nu) - &dku * &dyu)
            .try_inverse()
            .ok_or(AnalysisError::IllPosed)?;
        let ux = &m * &dku * &cy;
        let uk = &m * &cku;
        let uw = &m * &dku * &dyw;
        // y_meas = Cy x + Dyw w + Dyu u
        let yx = &cy + &dyu * &ux;
        let yk = &dyu * &uk;
        let yw = &dyw + &dyu * &uw;
        let n = np + nk;
        let mut a = DMatrix::zeros(n, n);
        a.view_mut((0, 0), (np, np))
            .copy_from(&(&self.a + &bu * &ux));
        a.view_mut((0, np), (np, nk)).copy_from(&(&bu * &uk));
        a.view_mut((np, 0), (nk, np)).copy_from(&(&k.b * &yx));
        a.view_mut((np, np), (nk, nk))
            .copy_from(&(&k.a + &k.b * &yk));
        let mut b = DMatrix::zeros(n, mw);
        b.view_mut((0, 0), (np, mw)).copy_from(&(&bw + &bu * &uw));
        b.view_mut((np, 0), (nk, mw)).copy_from(&(&k.b * &yw));
        let mut c = DMatrix::zeros(p_all + pk, n);
        c.view_mut((0, 0), (p_all, np))
            .copy_from(&(&self.c + &du * &ux));
        c.view_mut((0, np), (p_all, nk)).copy_from(&(&du * &uk));
        c.view_mut((p_all, 0), (pk, np)).copy_from(&(&dka * &yx));
        c.view_mut((p_all, np), (pk, nk))
            .copy_from(&(&cka + &dka * &yk));
        let mut d = DMatrix::zeros(p_all + pk, mw);
        d.view_mut((0, 0), (p_all, mw))
            .copy_from(&(&dw + &du * &uw));
        d.view_mut((p_all, 0), (pk, mw)).copy_from(&(&dka * &yw));
        Lti::new(a, b, c, d, self.dt)
    }

    /// The complex point of frequency `ω` rad/s: `s = jω`, or
    /// `z = e^{jωT}` for a discrete model.
    #[must_use]
    pub fn point(&self, omega: f64) -> Complex<f64> {
        match self.dt {
            None => Complex::new(0.0, omega),
            Some(t) => Complex::new((omega * t).cos(), (omega * t).sin()),
        }
    }

    /// `C (xI − A)⁻¹ B + D` at the complex point `x` (`s` or `z`).
    pub fn eval(&self, x: Complex<f64>) -> Result<DMatrix<Complex<f64>>, AnalysisError> {
        if self.n_states() == 0 {
            return Ok(self.d.map(|v| Complex::new(v, 0.0)));
        }
        freqresp::response(&self.a, &self.b, &self.c, &self.d, x).map_err(|_| AnalysisError::AtPole)
    }

    /// Frequency response at `ω` rad/s (see [`Self::point`]).
    pub fn freqresp(&self, omega: f64) -> Result<DMatrix<Complex<f64>>, AnalysisError> {
        self.eval(self.point(omega))
    }

    /// SISO frequency response at `ω` rad/s.
    pub fn freqresp_siso(&self, omega: f64) -> Result<Complex<f64>, AnalysisError> {
        if self.n_inputs() != 1 || self.n_outputs() != 1 {
            return Err(AnalysisError::Shape);
        }
        Ok(self.freqresp(omega)?[(0, 0)])
    }

    /// The static gain `G(0)` (continuous) or `G(1)` (discrete).
    pub fn dc_gain(&self) -> Result<DMatrix<Complex<f64>>, AnalysisError> {
        let x = match self.dt {
            None => Complex::new(0.0, 0.0),
            Some(_) => Complex::new(1.0, 0.0),
        };
        self.eval(x)
    }

    /// Eigenvalues of `A` (the poles, including any hidden modes); see
    /// [`spectrum`].
    pub fn poles(&self) -> Result<Vec<Complex<f64>>, AnalysisError> {
        eigenvalues(&self.a)
    }

    /// The same system with `A` balanced by an exact diagonal similarity
    /// (see [`balance`]): same transfer function, better-conditioned
    /// `(jωI − A)` solves.
    #[must_use]
    pub fn balanced(&self) -> Lti {
        let (a, d) = balance(&self.a);
        let n = self.n_states();
        let b = DMatrix::from_fn(n, self.n_inputs(), |i, j| self.b[(i, j)] / d[i]);
        let c = DMatrix::from_fn(self.n_outputs(), n, |i, j| self.c[(i, j)] * d[j]);
        Lti {
            a,
            b,
            c,
            d: self.d.clone(),
            dt: self.dt,
        }
    }

    /// How far the poles are from instability: the spectral abscissa
    /// `max Re λ` (continuous) or the spectral radius minus one
    /// `max |λ| − 1` (discrete). Negative means asymptotically stable.
    pub fn stability_abscissa(&self) -> Result<f64, AnalysisError> {
        let ev = self.poles()?;
        Ok(match self.dt {
            None => ev.iter().map(|l| l.re).fold(f64::NEG_INFINITY, f64::max),
            Some(_) => ev
                .iter()
                .map(|l| l.norm() - 1.0)
                .fold(f64::NEG_INFINITY, f64::max),
        })
    }

    /// The poles with the size their rounding errors scale with (see
    /// [`spectrum`]), for the stability tests of [`Spectrum`].
    pub fn spectrum(&self) -> Result<Spectrum, AnalysisError> {
        let (eigenvalues, norm) = spectrum(&self.a)?;
        Ok(Spectrum {
            eigenvalues,
            norm,
            discrete: self.is_discrete(),
        })
    }

    /// Asymptotic stability from the eigenvalues ([`Spectrum::is_stable`]).
    pub fn is_stable(&self) -> Result<bool, AnalysisError> {
        Ok(self.spectrum()?.is_stable())
    }

    /// [`Spectrum::census`] of the poles.
    pub fn pole_census(&self) -> Result<(usize, usize, usize), AnalysisError> {
        Ok(self.spectrum()?.census())
    }
}

/// The eigenvalues of a model's `A` and how precisely they are known.
#[derive(Clone, Debug, PartialEq)]
pub struct Spectrum {
    /// The eigenvalues (poles).
    pub eigenvalues: Vec<Complex<f64>>,
    /// The largest ∞-norm of the balanced diagonal blocks they were
    /// computed from ([`spectrum`]): their absolute rounding errors are a
    /// small multiple of `ε` times this.
    pub norm: f64,
    /// `true` for a discrete model (unit circle), `false` continuous.
    pub discrete: bool,
}

impl Spectrum {
    /// Asymptotic stability: every pole in the open left half-plane
    /// (continuous) or strictly inside the unit circle (discrete), with a
    /// margin of a few rounding errors (`64 ε ‖A_bal‖` continuous, `64 ε`
    /// discrete) so that an eigenvalue at 0 (or 1) never reads as stable by
    /// rounding. No poles: stable.
    #[must_use]
    pub fn is_stable(&self) -> bool {
        if self.discrete {
            self.eigenvalues
                .iter()
                .all(|l| l.norm() < 1.0 - 64.0 * f64::EPSILON)
        } else {
            let tol = 64.0 * f64::EPSILON * self.norm.max(1.0);
            self.eigenvalues.iter().all(|l| l.re < -tol)
        }
    }

    /// Count the unstable poles (`Re λ > tol`, or `|λ| > 1 + tol`), the
    /// poles on the stability boundary (within `tol`) and, of these, those
    /// at `s = 0` (`z = 1`): `(unstable, on_boundary, at_origin)`. `tol` is
    /// `1e-9 ‖A_bal‖` continuous, `1e-9` discrete.
    #[must_use]
    pub fn census(&self) -> (usize, usize, usize) {
        let scale = self.norm.max(1.0);
        let (mut unstable, mut boundary, mut origin) = (0, 0, 0);
        for l in &self.eigenvalues {
            let (dist, at0) = if self.discrete {
                (l.norm() - 1.0, (l - Complex::new(1.0, 0.0)).norm())
            } else {
                (l.re / scale, l.norm() / scale)
            };
            if dist > 1e-9 {
                unstable += 1;
            } else if dist >= -1e-9 {
                boundary += 1;
                if at0 <= 1e-9 {
                    origin += 1;
                }
            }
        }
        (unstable, boundary, origin)
    }
}

/// The ∞-norm (largest absolute row sum).
pub(crate) fn inf_norm(a: &DMatrix<f64>) -> f64 {
    a.row_iter()
        .map(|r| r.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// The spectrum of a real square matrix and the size its rounding errors
/// scale with: the eigenvalues, and the largest ∞-norm of the balanced
/// diagonal blocks they were computed from.
///
/// Interconnections in series are block lower-triangular, so `A` is first
/// split into its finest leading block-triangular partition (a split at `k`
/// where `A[0..k, k..n]` is exactly zero): each block's eigenvalues are
/// computed apart, so structurally repeated poles — a double integrator, a
/// plant pole at 0 in series with a controller integrator — stay exactly
/// where they are instead of splitting by `ε^{1/m}`. Each block is balanced
/// (Parlett–Reinsch, powers of two: exact) and decomposed by nalgebra's
/// real Schur form.
pub fn spectrum(a: &DMatrix<f64>) -> Result<(Vec<Complex<f64>>, f64), AnalysisError> {
    let mut out = Vec::with_capacity(a.nrows());
    let mut norm = 0.0f64;
    let mut start = 0;
    let n = a.nrows();
    while start < n {
        // Smallest end such that A[start..end, end..n] == 0.
        let mut end = start + 1;
        while end < n {
            let zero = (start..end).all(|i| (end..n).all(|j| a[(i, j)] == 0.0));
            if zero {
                break;
            }
            end += 1;
        }
        let block = a
            .view((start, start), (end - start, end - start))
            .into_owned();
        let (bal, _) = balance(&block);
        norm = norm.max(inf_norm(&bal));
        if bal.nrows() == 1 {
            out.push(Complex::new(bal[(0, 0)], 0.0));
        } else {
            let schur = nalgebra::linalg::Schur::try_new(bal, f64::EPSILON, 10_000)
                .ok_or(AnalysisError::NoConvergence)?;
            out.extend(schur.complex_eigenvalues().iter().copied());
        }
        start = end;
    }
    Ok((out, norm))
}

/// Eigenvalues of a real square matrix (see [`spectrum`]).
pub fn eigenvalues(a: &DMatrix<f64>) -> Result<Vec<Complex<f64>>, AnalysisError> {
    Ok(spectrum(a)?.0)
}

/// Diagonal similarity `D⁻¹ A D` (powers of two) that equalises row and
/// column norms (LAPACK `gebal` without permutations): eigenvalues exactly
/// unchanged, rounding errors of later steps relative to a smaller norm.
/// Returns the balanced matrix and the diagonal of `D`.
pub fn balance(a: &DMatrix<f64>) -> (DMatrix<f64>, Vec<f64>) {
    let n = a.nrows();
    let mut m = a.clone();
    let mut d = vec![1.0; n];
    let radix = 2.0f64;
    for _ in 0..100 {
        let mut converged = true;
        for i in 0..n {
            let mut c = 0.0;
            let mut r = 0.0;
            for j in 0..n {
                if j != i {
                    c += m[(j, i)].abs();
                    r += m[(i, j)].abs();
                }
            }
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let s = c + r;
            let mut f = 1.0;
            let (mut cc, mut rr) = (c, r);
            while cc < rr / radix {
                cc *= radix;
                rr /= radix;
                f *= radix;
            }
            while cc >= rr * radix {
                cc /= radix;
                rr *= radix;
                f /= radix;
            }
            if (cc + rr) < 0.95 * s {
                converged = false;
                d[i] *= f;
                for j in 0..n {
                    m[(i, j)] /= f;
                }
                for j in 0..n {
                    m[(j, i)] *= f;
                }
            }
        }
        if converged {
            break;
        }
    }
    (m, d)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn siso(l: &Lti, w: f64) -> Complex<f64> {
        l.freqresp_siso(w).unwrap()
    }

    #[test]
    fn quadratic_realises_the_rational_function() {
        let num = [0.5, 3.0, 40.0];
        let den = [2.0, 30.0, 800.0];
        let l = Lti::quadratic(num, den, None).unwrap();
        for &w in &[0.1, 5.0, 20.0, 300.0] {
            let s = Complex::new(0.0, w);
            let want =
                (s * s * num[0] + s * num[1] + num[2]) / (s * s * den[0] + s * den[1] + den[2]);
            assert!((siso(&l, w) - want).norm() < 1e-14 * want.norm());
        }
        let first = Lti::quadratic([0.0, 2.0, 1.0], [0.0, 1.0, 4.0], None).unwrap();
        let s = Complex::new(0.0, 3.0);
        let want = (s * 2.0 + 1.0) / (s + 4.0);
        assert!((siso(&first, 3.0) - want).norm() < 1e-15);
        assert_eq!(
            Lti::quadratic([1.0, 0.0, 0.0], [0.0, 1.0, 1.0], None),
            Err(AnalysisError::Improper)
        );
    }

    #[test]
    fn series_append_add_and_feedback_compose_responses() {
        let g1 = Lti::quadratic([0.0, 0.0, 4.0], [1.0, 1.0, 4.0], None).unwrap();
        let g2 = Lti::quadratic([0.0, 1.0, 0.0], [0.0, 1.0, 10.0], None).unwrap();
        let w = 1.7;
        let (h1, h2) = (siso(&g1, w), siso(&g2, w));
        assert!((siso(&g1.series(&g2).unwrap(), w) - h1 * h2).norm() < 1e-14);
        assert!((siso(&g1.add(&g2).unwrap(), w) - (h1 + h2)).norm() < 1e-14);
        assert!((siso(&g1.scaled(-2.0), w) + h1 * 2.0).norm() < 1e-14);
        let t = g1.series(&g2).unwrap().unity_feedback().unwrap();
        let l = h1 * h2;
        assert!((siso(&t, w) - l / (l + 1.0)).norm() < 1e-14);
        let both = g1.append(&g2).unwrap();
        let r = both.freqresp(w).unwrap();
        assert!((r[(0, 0)] - h1).norm() < 1e-15 && r[(0, 1)].norm() == 0.0);
    }

    #[test]
    fn close_with_matches_the_algebra() {
        // Plant y = [P u + w]: inputs [w, u], output y. Controller u = −K y
        // ⇒ y = w / (1 + K P).
        let p = Lti::quadratic([0.0, 0.0, 1.0], [1.0, 0.5, 0.0], None).unwrap();
        let plant = Lti::gain_matrix(DMatrix::from_row_slice(1, 2, &[1.0, 0.0]), None)
            .add(
                &Lti::gain_matrix(DMatrix::from_row_slice(1, 2, &[0.0, 1.0]), None)
                    .series(&p)
                    .unwrap(),
            )
            .unwrap();
        let k = Lti::quadratic([0.0, -3.0, -2.0], [0.0, 1.0, 5.0], None).unwrap();
        let cl = plant.close_with(&k, &[0], 1).unwrap();
        let w = 2.3;
        let (hp, hk) = (siso(&p, w), siso(&k, w));
        let want = Complex::new(1.0, 0.0) / (Complex::new(1.0, 0.0) - hk * hp);
        assert!((siso(&cl, w) - want).norm() < 1e-14 * want.norm());
    }

    #[test]
    fn stability_tests_respect_structural_zero_poles() {
        let integ = Lti::quadratic([0.0, 0.0, 1.0], [0.0, 1.0, 0.0], None).unwrap();
        assert!(!integ.is_stable().unwrap());
        assert_eq!(integ.pole_census().unwrap(), (0, 1, 1));
        let lag = Lti::quadratic([0.0, 0.0, 1.0], [0.0, 1.0, 1.0], None).unwrap();
        assert!(lag.is_stable().unwrap());
        let dz = Lti::biquad([1.0, 0.0, 0.0], [-1.0, 0.0], 1e-3).unwrap();
        assert!(!dz.is_stable().unwrap());
    }
}
