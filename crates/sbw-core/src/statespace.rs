//! Fixed-size state-space models `ẋ = A x + B u, y = C x + D u` and their
//! discrete counterparts `x[k+1] = A x[k] + B u[k], y[k] = C x[k] + D u[k]`
//! (the convention of `scipy.signal.dlsim`: the output at step k is read
//! before the state advances).

use nalgebra::{SMatrix, SVector};

use crate::discretize::{self, C2dError};
use crate::Real;

/// A continuous-time model with `N` states, `M` inputs, `P` outputs (f64:
/// continuous models are design objects).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StateSpace<const N: usize, const M: usize, const P: usize> {
    /// State matrix.
    pub a: SMatrix<f64, N, N>,
    /// Input matrix.
    pub b: SMatrix<f64, N, M>,
    /// Output matrix.
    pub c: SMatrix<f64, P, N>,
    /// Feed-through matrix.
    pub d: SMatrix<f64, P, M>,
}

/// A discrete-time model at sample time `dt`, in the scalar type `T` it is
/// stepped in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiscreteStateSpace<T: Real, const N: usize, const M: usize, const P: usize> {
    /// State matrix.
    pub a: SMatrix<T, N, N>,
    /// Input matrix.
    pub b: SMatrix<T, N, M>,
    /// Output matrix.
    pub c: SMatrix<T, P, N>,
    /// Feed-through matrix.
    pub d: SMatrix<T, P, M>,
    /// Sample time \[s\].
    pub dt: f64,
}

impl<const N: usize, const M: usize, const P: usize> StateSpace<N, M, P> {
    /// Exact zero-order-hold discretisation at `dt` (see
    /// [`discretize::zoh`]); `C` and `D` are unchanged.
    pub fn zoh(&self, dt: f64) -> Result<DiscreteStateSpace<f64, N, M, P>, C2dError> {
        let (a, b) = discretize::zoh(&self.a, &self.b, dt)?;
        Ok(DiscreteStateSpace {
            a,
            b,
            c: self.c,
            d: self.d,
            dt,
        })
    }

    /// Tustin (bilinear) discretisation at `dt`, optionally pre-warped at
    /// `prewarp` rad/s (see [`discretize::tustin`]).
    pub fn tustin(
        &self,
        dt: f64,
        prewarp: Option<f64>,
    ) -> Result<DiscreteStateSpace<f64, N, M, P>, C2dError> {
        let (a, b, c, d) = discretize::tustin(&self.a, &self.b, &self.c, &self.d, dt, prewarp)?;
        Ok(DiscreteStateSpace { a, b, c, d, dt })
    }
}

impl<const N: usize, const M: usize, const P: usize> DiscreteStateSpace<f64, N, M, P> {
    /// Round the (f64) design to the scalar type the loop runs in.
    #[must_use]
    pub fn cast<T: Real>(&self) -> DiscreteStateSpace<T, N, M, P> {
        DiscreteStateSpace {
            a: self.a.map(T::of),
            b: self.b.map(T::of),
            c: self.c.map(T::of),
            d: self.d.map(T::of),
            dt: self.dt,
        }
    }
}

impl<T: Real, const N: usize, const M: usize, const P: usize> DiscreteStateSpace<T, N, M, P> {
    /// One step: returns `y[k] = C x[k] + D u[k]` and advances
    /// `x ← A x + B u`. Allocation-free, O(N(N+M+P)).
    #[inline]
    pub fn step(&self, x: &mut SVector<T, N>, u: &SVector<T, M>) -> SVector<T, P> {
        let y = self.c * *x + self.d * u;
        *x = self.a * *x + self.b * u;
        y
    }
}
