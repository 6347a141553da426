//! Shared helpers of the integration tests: the golden-data schema written by
//! `tests/data/gen_golden.py`, loading, and the error measures the tests
//! state their tolerances in.
//!
//! Error measure (used everywhere unless a test says otherwise): the
//! **norm-wise relative error** of a matrix, vector or signal,
//!
//! ```text
//! err(got, want) = max_i |got_i − want_i| / max_i |want_i|
//! ```
//!
//! (the ∞-norm of the difference over the ∞-norm of the reference; the plain
//! max abs difference when the reference is identically zero).

#![allow(dead_code)] // each test binary uses its own subset

use std::collections::BTreeMap;
use std::ops::Index;
use std::path::PathBuf;
use std::sync::OnceLock;

use serde::de::DeserializeOwned;
use serde::Deserialize;

use sbw::core::params::{ArmParams, Params, PlantParams, ReferenceParams};

// ---------------------------------------------------------------------------
// Error measures
// ---------------------------------------------------------------------------

/// Norm-wise relative error `max|got − want| / max|want|` (module docs).
pub fn rel_err(got: &[f64], want: &[f64]) -> f64 {
    assert_eq!(got.len(), want.len(), "length mismatch");
    let diff = got
        .iter()
        .zip(want)
        .map(|(g, w)| (g - w).abs())
        .fold(0.0, f64::max);
    let scale = want.iter().map(|w| w.abs()).fold(0.0, f64::max);
    // NaN in `got` must not hide behind f64::max (which drops NaN).
    if got.iter().any(|g| !g.is_finite()) {
        return f64::INFINITY;
    }
    if scale == 0.0 {
        diff
    } else {
        diff / scale
    }
}

/// Norm-wise relative error of a matrix (nalgebra or anything indexable by
/// `(row, col)`) of shape `shape` against a row-major golden matrix.
pub fn mat_err<M>(got: &M, shape: (usize, usize), want: &[Vec<f64>]) -> f64
where
    M: Index<(usize, usize), Output = f64>,
{
    assert_eq!(want.len(), shape.0, "row count");
    let mut g = Vec::with_capacity(shape.0 * shape.1);
    let mut w = Vec::with_capacity(shape.0 * shape.1);
    for (i, row) in want.iter().enumerate() {
        assert_eq!(row.len(), shape.1, "column count");
        for (j, &v) in row.iter().enumerate() {
            g.push(got[(i, j)]);
            w.push(v);
        }
    }
    rel_err(&g, &w)
}

/// Multiply two polynomials (coefficient vectors in the same power order).
pub fn polymul(a: &[f64], b: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; a.len() + b.len() - 1];
    for (i, x) in a.iter().enumerate() {
        for (j, y) in b.iter().enumerate() {
            out[i + j] += x * y;
        }
    }
    out
}

/// The worst of a set of named errors, for the summary lines the tests
/// print (`cargo test -- --nocapture`).
#[derive(Debug, Default)]
pub struct Worst {
    pub err: f64,
    pub at: String,
}

impl Worst {
    /// Record `err` measured at `at` if it is the worst so far (NaN counts
    /// as worst).
    pub fn record(&mut self, err: f64, at: impl FnOnce() -> String) {
        if err.is_nan() || err > self.err || self.at.is_empty() {
            self.err = if err.is_nan() { f64::INFINITY } else { err };
            self.at = at();
        }
    }

    /// Assert the worst error is within `tol`.
    pub fn check(&self, what: &str, tol: f64) {
        assert!(
            self.err <= tol,
            "{what}: worst error {:e} exceeds {tol:e} at {}",
            self.err,
            self.at
        );
    }
}

/// Worst errors by name, printed together and then checked against one
/// tolerance, so a failing run still shows every measured error.
#[derive(Debug, Default)]
pub struct Report(BTreeMap<String, Worst>);

impl Report {
    /// Record `err` measured at `at` under `key`.
    pub fn record(&mut self, key: impl Into<String>, err: f64, at: impl FnOnce() -> String) {
        self.0.entry(key.into()).or_default().record(err, at);
    }

    /// Print every line, then assert each worst error is within `tol`.
    pub fn check(&self, tol: f64) {
        assert!(!self.0.is_empty(), "nothing was measured");
        for (what, w) in &self.0 {
            println!(
                "{what:<48} worst {:>9.2e} (tol {tol:.0e}) at {}",
                w.err, w.at
            );
        }
        for (what, w) in &self.0 {
            w.check(what, tol);
        }
    }
}

// ---------------------------------------------------------------------------
// Golden data schema (tests/data/gen_golden.py)
// ---------------------------------------------------------------------------

fn golden_path(file: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/golden")
        .join(file)
}

/// Parse one golden file.
pub fn load<T: DeserializeOwned>(file: &str) -> T {
    let path = golden_path(file);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| {
        panic!(
            "{}: {e} (regenerate with `python tests/data/gen_golden.py`)",
            path.display()
        )
    });
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Row-major `A, B, C, D`.
#[derive(Debug, Deserialize)]
pub struct Matrices {
    pub a: Vec<Vec<f64>>,
    pub b: Vec<Vec<f64>>,
    pub c: Vec<Vec<f64>>,
    pub d: Vec<Vec<f64>>,
}

/// One plant discretisation of `plant.json`.
#[derive(Debug, Deserialize)]
pub struct Method {
    pub name: String,
    /// `"zoh"` or `"tustin"`.
    pub kind: String,
    pub dt: f64,
    pub prewarp: Option<f64>,
}

#[derive(Debug, Deserialize)]
pub struct PlantJson {
    pub j_s: f64,
    pub b_s: f64,
    pub c_tb: f64,
    pub k_tb: f64,
    pub j_mot: f64,
    pub b_mot: f64,
}

#[derive(Debug, Deserialize)]
pub struct ArmJson {
    pub j_arm: f64,
    pub c_arm: f64,
    pub k_arm: f64,
}

#[derive(Debug, Deserialize)]
pub struct ConfigGolden {
    pub continuous: Matrices,
    /// By method name.
    pub discrete: BTreeMap<String, Matrices>,
}

#[derive(Debug, Deserialize)]
pub struct PlantCase {
    pub name: String,
    pub plant: PlantJson,
    pub arm: ArmJson,
    /// By configuration name (`hands_off`, `rigid`, `impedance`).
    pub configs: BTreeMap<String, ConfigGolden>,
}

impl PlantCase {
    /// The start preset with this case's plant and arm.
    pub fn params(&self) -> Params {
        let (p, a) = (&self.plant, &self.arm);
        let mut params = Params::start();
        params.plant = PlantParams {
            j_s: p.j_s,
            b_s: p.b_s,
            c_tb: p.c_tb,
            k_tb: p.k_tb,
            j_mot: p.j_mot,
            b_mot: p.b_mot,
        };
        params.arm = ArmParams {
            j_arm: a.j_arm,
            c_arm: a.c_arm,
            k_arm: a.k_arm,
        };
        params
    }
}

#[derive(Debug, Deserialize)]
pub struct PlantGolden {
    pub methods: Vec<Method>,
    pub cases: Vec<PlantCase>,
}

/// Section design parameters; which fields are set depends on `kind`.
#[derive(Debug, Deserialize)]
pub struct SectionParams {
    pub omega_f: Option<f64>,
    pub d_f: Option<f64>,
    pub num: Option<[f64; 3]>,
    pub den: Option<[f64; 3]>,
    pub ts: f64,
    pub prewarp: Option<f64>,
}

/// One biquad run by `scipy.signal.lfilter`.
#[derive(Debug, Deserialize)]
pub struct SectionGolden {
    pub name: String,
    /// `lowpass`, `lowpass_derivative`, `lowpass_second_derivative`, `bilinear`.
    pub kind: String,
    pub params: SectionParams,
    /// `[b0, b1, b2]`.
    pub b: Vec<f64>,
    /// `[1, a1, a2]`.
    pub a: Vec<f64>,
    /// `lfilter(b, a, input)`.
    pub y: Vec<f64>,
}

#[derive(Debug, Deserialize)]
pub struct Tf {
    pub b: Vec<f64>,
    pub a: Vec<f64>,
}

#[derive(Debug, Deserialize)]
pub struct Response {
    pub re: Vec<f64>,
    pub im: Vec<f64>,
}

/// A discrete cascade computed by scipy.
#[derive(Debug, Deserialize)]
pub struct CascadeGolden {
    /// `zpk2sos` layout.
    pub sos: Vec<[f64; 6]>,
    /// The whole transfer function in z⁻¹ (`zpk2tf`).
    pub tf: Tf,
    /// `sosfilt(sos, input)`.
    pub y: Vec<f64>,
    /// `freqz_zpk` at the file's `theta`.
    pub response: Response,
}

#[derive(Debug, Deserialize)]
pub struct Modes {
    pub j_ref: f64,
    pub c_ref: f64,
    pub yaw_hz: f64,
    pub yaw_zeta: f64,
    pub pinion_hz: f64,
    pub pinion_zeta: f64,
    pub zeta_z: f64,
}

#[derive(Debug, Deserialize)]
pub struct ReferenceGolden {
    pub name: String,
    pub modes: Modes,
    pub num: [f64; 3],
    pub den: [f64; 5],
    pub omega_f: f64,
    pub d_f: f64,
    pub ts: f64,
    pub g_ref: CascadeGolden,
    pub g_ref_inv_f: CascadeGolden,
}

impl ReferenceGolden {
    /// The reference as sbw builds it from the modal description.
    pub fn params(&self) -> ReferenceParams {
        let m = &self.modes;
        ReferenceParams::from_modes(
            m.j_ref,
            m.c_ref,
            m.yaw_hz,
            m.yaw_zeta,
            m.pinion_hz,
            m.pinion_zeta,
            m.zeta_z,
            self.omega_f,
            self.d_f,
        )
    }
}

#[derive(Debug, Deserialize)]
pub struct FiltersGolden {
    pub ts: f64,
    pub input: Vec<f64>,
    pub sections: Vec<SectionGolden>,
    pub freq_hz: Vec<f64>,
    /// `2π f T_s` [rad/sample] of `freq_hz`.
    pub theta: Vec<f64>,
    pub references: Vec<ReferenceGolden>,
}

/// `plant.json`, parsed once per test binary.
pub fn plant_golden() -> &'static PlantGolden {
    static CELL: OnceLock<PlantGolden> = OnceLock::new();
    CELL.get_or_init(|| load("plant.json"))
}

/// `filters.json`, parsed once per test binary.
pub fn filters_golden() -> &'static FiltersGolden {
    static CELL: OnceLock<FiltersGolden> = OnceLock::new();
    CELL.get_or_init(|| load("filters.json"))
}
