//! NumPy ⇄ Rust conversions, each check naming the argument.
//!
//! Inputs arrive as `PyArrayLikeDyn<f64, AllowTypeChange>`, so lists and
//! integer arrays are accepted like `numpy.asarray(x, dtype=float)` would;
//! the dimensionality is checked here rather than by the extractor so a
//! wrong shape is a `ValueError` that names the argument. Data is copied
//! out of the NumPy buffer before any work runs without the GIL (another
//! Python thread may write to an array it shares with us).

use nalgebra::{DMatrix, Dim, Matrix, RawStorage};
use numpy::ndarray::{Array2, ArrayD, ArrayViewD, Ix2, IxDyn};
use numpy::{Complex64, IntoPyArray, PyArray1, PyArray2, PyArrayDyn};
use pyo3::prelude::*;

use crate::error::ArgError;

/// `(2, 3)` style, as NumPy prints shapes.
pub fn shape_str(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(usize::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// A 2-D array as a `DMatrix`, rejecting other dimensionalities and
/// non-finite entries.
pub fn to_dmatrix(arg: &'static str, a: &ArrayViewD<'_, f64>) -> Result<DMatrix<f64>, ArgError> {
    let a2 = a.view().into_dimensionality::<Ix2>().map_err(|_| {
        ArgError::new(
            arg,
            format!("must be a 2-D array, got shape {}", shape_str(a.shape())),
        )
    })?;
    if !a2.iter().all(|v| v.is_finite()) {
        return Err(ArgError::new(
            arg,
            "contains non-finite values (NaN or inf)",
        ));
    }
    let (rows, cols) = a2.dim();
    // Logical (i, j) indexing: correct for any memory order or strides.
    Ok(DMatrix::from_fn(rows, cols, |i, j| a2[[i, j]]))
}

/// A 1-D array as a `Vec` (any finite or non-finite values: signal data).
pub fn to_vec1(arg: &'static str, a: &ArrayViewD<'_, f64>) -> Result<Vec<f64>, ArgError> {
    if a.ndim() != 1 {
        return Err(ArgError::new(
            arg,
            format!("must be a 1-D array, got shape {}", shape_str(a.shape())),
        ));
    }
    Ok(a.iter().copied().collect())
}

/// An `n × 6` array in scipy's `sos` layout, one `[b0, b1, b2, a0, a1, a2]`
/// per row.
pub fn to_sos_rows(arg: &'static str, a: &ArrayViewD<'_, f64>) -> Result<Vec<[f64; 6]>, ArgError> {
    let bad_shape = || {
        ArgError::new(
            arg,
            format!(
                "must have shape (n_sections, 6), got {}",
                shape_str(a.shape())
            ),
        )
    };
    let a2 = a
        .view()
        .into_dimensionality::<Ix2>()
        .map_err(|_| bad_shape())?;
    if a2.ncols() != 6 {
        return Err(bad_shape());
    }
    Ok(a2
        .rows()
        .into_iter()
        .map(|row| core::array::from_fn(|j| row[j]))
        .collect())
}

/// Any nalgebra matrix (fixed or dynamic) as a new C-ordered float64 array.
pub fn matrix_to_pyarray<'py, R: Dim, C: Dim, S: RawStorage<f64, R, C>>(
    py: Python<'py>,
    m: &Matrix<f64, R, C, S>,
) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((m.nrows(), m.ncols()), |(i, j)| m[(i, j)]).into_pyarray(py)
}

/// Rows of six as an `n × 6` float64 array.
pub fn rows_to_pyarray<'py>(py: Python<'py>, rows: &[[f64; 6]]) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((rows.len(), 6), |(i, j)| rows[i][j]).into_pyarray(py)
}

/// Any-dimensional array as its values (logical order) and shape, rejecting
/// non-finite entries.
pub fn to_vec_finite(
    arg: &'static str,
    a: &ArrayViewD<'_, f64>,
) -> Result<(Vec<f64>, Vec<usize>), ArgError> {
    if !a.iter().all(|v| v.is_finite()) {
        return Err(ArgError::new(
            arg,
            "contains non-finite values (NaN or inf)",
        ));
    }
    Ok((a.iter().copied().collect(), a.shape().to_vec()))
}

/// Complex values in logical order as a new complex128 array of `shape`.
pub fn complex_to_pyarray<'py>(
    py: Python<'py>,
    values: Vec<Complex64>,
    shape: &[usize],
) -> PyResult<Bound<'py, PyArrayDyn<Complex64>>> {
    let a = ArrayD::from_shape_vec(IxDyn(shape), values)
        .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?;
    Ok(a.into_pyarray(py))
}

/// Complex values as a new 1-D complex128 array.
pub fn complex_vec_to_pyarray<'py>(
    py: Python<'py>,
    values: Vec<Complex64>,
) -> Bound<'py, PyArray1<Complex64>> {
    values.into_pyarray(py)
}

#[cfg(test)]
mod tests {
    use super::*;
    use numpy::ndarray::{arr1, arr2};

    #[test]
    fn dmatrix_keeps_logical_order_for_transposed_views() {
        let a = arr2(&[[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]);
        let t = a.t().into_dyn(); // Fortran-ordered view
        let m = to_dmatrix("A", &t).unwrap();
        assert_eq!(m.shape(), (3, 2));
        assert_eq!(m[(0, 1)], 4.0);
        assert_eq!(m[(2, 0)], 3.0);
    }

    #[test]
    fn shape_and_finiteness_errors_name_the_argument() {
        let v = arr1(&[1.0, 2.0]).into_dyn();
        let e = to_dmatrix("B", &v.view()).unwrap_err();
        assert_eq!(
            e.to_string(),
            "argument `B`: must be a 2-D array, got shape (2,)"
        );
        let n = arr2(&[[f64::NAN]]).into_dyn();
        assert_eq!(to_dmatrix("C", &n.view()).unwrap_err().arg, "C");
        let s = arr2(&[[1.0; 5]]).into_dyn();
        let e = to_sos_rows("sos", &s.view()).unwrap_err();
        assert!(e.to_string().contains("(1, 5)"), "{e}");
    }
}
