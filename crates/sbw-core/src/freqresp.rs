//! Frequency responses straight from state space: `G(s) = C (sI − A)⁻¹ B + D`
//! by a complex LU solve of `(sI − A) X = B` — never by evaluating the
//! polynomials of a high-order transfer function, whose coefficients lose
//! the accuracy that the state-space form keeps. Continuous at `s = jω`,
//! discrete at `z = e^{jωT}`. Generic over nalgebra dimensions (fixed here,
//! dynamic in the Python bindings).
//!
//! ```
//! use sbw_core::freqresp::response;
//! use sbw_core::nalgebra::{Complex, Matrix1};
//! // 1/(s + 2) at s = j2: (2 − 2j)/8
//! let g = response(&Matrix1::new(-2.0), &Matrix1::new(1.0), &Matrix1::new(1.0),
//!                  &Matrix1::new(0.0), Complex::new(0.0, 2.0)).unwrap();
//! assert!((g[0] - Complex::new(0.25, -0.25)).norm() < 1e-15);
//! ```

use nalgebra::{allocator::Allocator, Complex, DefaultAllocator, Dim, OMatrix};

use crate::linalg::{solve_in_place, Singular};
use crate::statespace::{DiscreteStateSpace, StateSpace};

/// `C (sI − A)⁻¹ B + D` at the complex point `s` (use `z` for a discrete
/// model). Fails only when `s` is an eigenvalue of `A` to working precision.
pub fn response<N, M, P>(
    a: &OMatrix<f64, N, N>,
    b: &OMatrix<f64, N, M>,
    c: &OMatrix<f64, P, N>,
    d: &OMatrix<f64, P, M>,
    s: Complex<f64>,
) -> Result<OMatrix<Complex<f64>, P, M>, Singular>
where
    N: Dim,
    M: Dim,
    P: Dim,
    DefaultAllocator: Allocator<N, N> + Allocator<N, M> + Allocator<P, N> + Allocator<P, M>,
{
    let (rows, cols) = a.shape_generic();
    let mut lhs = OMatrix::<Complex<f64>, N, N>::from_fn_generic(rows, cols, |i, j| {
        let diag = if i == j { s } else { Complex::new(0.0, 0.0) };
        diag - Complex::new(a[(i, j)], 0.0)
    });
    let mut x = b.map(|v| Complex::new(v, 0.0));
    solve_in_place(&mut lhs, &mut x)?;
    let cc = c.map(|v| Complex::new(v, 0.0));
    Ok(cc * x + d.map(|v| Complex::new(v, 0.0)))
}

impl<const N: usize, const M: usize, const P: usize> StateSpace<N, M, P> {
    /// Continuous response at `ω` rad/s.
    pub fn freqresp(&self, omega: f64) -> Result<nalgebra::SMatrix<Complex<f64>, P, M>, Singular> {
        response(&self.a, &self.b, &self.c, &self.d, Complex::new(0.0, omega))
    }
}

impl<const N: usize, const M: usize, const P: usize> DiscreteStateSpace<f64, N, M, P> {
    /// Discrete response at `ω` rad/s, `z = e^{jωT}`.
    pub fn freqresp(&self, omega: f64) -> Result<nalgebra::SMatrix<Complex<f64>, P, M>, Singular> {
        let th = omega * self.dt;
        let z = Complex::new(libm::cos(th), libm::sin(th));
        response(&self.a, &self.b, &self.c, &self.d, z)
    }
}

#[cfg(test)]
mod tests {
    use crate::params::Params;
    use crate::plant::{self, out};
    use nalgebra::Complex;

    #[test]
    fn passive_motor_response_is_eq5_for_a_stiff_bar() {
        // With M_mot = 0, θ_mot/M_tb = 1/(J_mot s² + b_mot s) exactly (eq. 5,
        // from (2) alone, whatever the torsion bar): check the ratio of two
        // plant outputs to the same input.
        let p = Params::start();
        let ss = plant::rigid(&p);
        for &w in &[0.5, 5.0, 50.0, 500.0] {
            let g = ss.freqresp(w).unwrap();
            let ratio = g[(out::THETA_MOT, 0)] / g[(out::M_TB, 0)];
            let s = Complex::new(0.0, w);
            let want = Complex::new(1.0, 0.0) / (s * s * p.plant.j_mot + s * p.plant.b_mot);
            // cond(jωI − A) ≈ ‖A‖/ω ≈ 5e5 at 0.5 rad/s: allow 1e-10.
            assert!(
                (ratio - want).norm() <= 1e-10 * want.norm(),
                "{w}: {ratio} vs {want}"
            );
        }
    }

    #[test]
    fn discrete_response_approaches_continuous_at_low_frequency() {
        let p = Params::start();
        let ss = plant::hands_off(&p);
        let dss = ss.zoh(1e-4).unwrap();
        let w = 2.0;
        let gc = ss.freqresp(w).unwrap()[(out::M_TB, 1)];
        let gd = dss.freqresp(w).unwrap()[(out::M_TB, 1)];
        // ZOH adds the half-sample delay e^{−jωT/2}: relative error ≈ ωT/2.
        assert!((gd - gc).norm() / gc.norm() < 2e-4, "{gd} vs {gc}");
    }
}
