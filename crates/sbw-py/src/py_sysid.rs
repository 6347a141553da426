//! The `#[pyfunction]`s of system identification ([`crate::sysid`]). Their
//! doc comments are the Python docstrings; `python/sbw/_sbw.pyi` carries the
//! same text.

use std::borrow::Cow;

use numpy::{Complex64, IntoPyArray, PyArray1};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

use sbw_analysis::sysid::{self, Frf, Welch};

use crate::arrays;
use crate::error::ArgError;
use crate::sysid::{self as sy, sysid_error, ModelArgs, TestName};
use crate::ArrayIn;

type F64Array<'py> = Bound<'py, PyArray1<f64>>;

fn nperseg_arg(nperseg: Option<i64>, len: usize) -> Result<usize, ArgError> {
    match nperseg {
        // scipy's default; scipy shrinks it to a shorter signal (with a
        // warning), here a shorter signal is an error.
        None => {
            let _ = len;
            Ok(256)
        }
        Some(n) if n >= 1 => usize::try_from(n).map_err(|_| ArgError::new("nperseg", "too large")),
        Some(_) => Err(ArgError::new("nperseg", "must be >= 1")),
    }
}

fn count_arg(arg: &'static str, v: Option<i64>) -> Result<Option<usize>, ArgError> {
    v.map(|n| usize::try_from(n).map_err(|_| ArgError::new(arg, "must be >= 0")))
        .transpose()
}

fn default_detrend(py: Python<'_>) -> Bound<'_, PyAny> {
    PyString::new(py, "constant").into_any()
}

#[allow(clippy::too_many_arguments)]
fn config(
    py: Python<'_>,
    len: usize,
    fs: f64,
    nperseg: Option<i64>,
    noverlap: Option<i64>,
    nfft: Option<i64>,
    window: &str,
    detrend: Option<&Bound<'_, PyAny>>,
    scaling: &str,
) -> PyResult<Welch> {
    let d = default_detrend(py);
    sy::welch_config(
        fs,
        nperseg_arg(nperseg, len)?,
        count_arg("noverlap", noverlap)?,
        count_arg("nfft", nfft)?,
        window,
        detrend.unwrap_or(&d),
        scaling,
    )
}

/// Power spectral density by Welch's method, as ``scipy.signal.welch``.
///
/// Same conventions as scipy (periodic Hann window, ``noverlap = nperseg//2``,
/// constant detrending per segment, one-sided, mean over segments; density
/// [units²/Hz] or spectrum [units²] scaling). Trailing samples that do not
/// fill a segment are unused, as in scipy. Differences, all refusals: a
/// signal shorter than ``nperseg`` (scipy shrinks ``nperseg`` with a
/// warning) and non-finite samples (scipy propagates NaN) raise
/// ``ValueError``.
///
/// Parameters
/// ----------
/// x
///     1-D signal.
/// fs
///     Sampling frequency [Hz].
/// nperseg
///     Segment length (default 256).
/// noverlap
///     Overlap (default ``nperseg // 2``), ``< nperseg``.
/// nfft
///     FFT length (default ``nperseg``), ``>= nperseg``.
/// window
///     ``"hann"`` or ``"boxcar"``.
/// detrend
///     ``"constant"``, ``"linear"`` or ``False``.
/// scaling
///     ``"density"`` or ``"spectrum"``.
///
/// Returns
/// -------
/// f, Pxx
///     float64 arrays of length ``nfft // 2 + 1``.
///
/// Raises
/// ------
/// ValueError
///     A bad shape, length, setting or sample; the message names the argument.
#[pyfunction]
#[pyo3(
    signature = (x, fs = 1.0, nperseg = None, noverlap = None, nfft = None,
                 window = Cow::Borrowed("hann"), detrend = None, scaling = Cow::Borrowed("density")),
    text_signature = "(x, fs=1.0, nperseg=None, noverlap=None, nfft=None, window='hann', \
        detrend='constant', scaling='density')"
)]
#[allow(clippy::too_many_arguments)]
pub fn welch<'py>(
    py: Python<'py>,
    x: ArrayIn<'py>,
    fs: f64,
    nperseg: Option<i64>,
    noverlap: Option<i64>,
    nfft: Option<i64>,
    window: Cow<'_, str>,
    detrend: Option<&Bound<'py, PyAny>>,
    scaling: Cow<'_, str>,
) -> PyResult<(F64Array<'py>, F64Array<'py>)> {
    let x = arrays::to_vec1("x", &x.as_array())?;
    let cfg = config(
        py,
        x.len(),
        fs,
        nperseg,
        noverlap,
        nfft,
        &window,
        detrend,
        &scaling,
    )?;
    let (f, p) = py
        .detach(move || sysid::welch(&x, &cfg))
        .map_err(|e| sysid_error(e, "x", "x"))?;
    Ok((f.into_pyarray(py), p.into_pyarray(py)))
}

/// Cross spectral density by Welch's method, as ``scipy.signal.csd``.
///
/// ``Pxy = mean over segments of conj(X) · Y`` (scaled as :func:`welch`):
/// the conjugate is on the **first** argument, as in scipy, so
/// ``csd(u, y) / welch(u)`` is the frequency response from ``u`` to ``y``.
/// Arguments as :func:`welch`; ``x`` and ``y`` must have equal lengths
/// (scipy zero-pads the shorter one).
///
/// Returns
/// -------
/// f, Pxy
///     float64 and complex128 arrays of length ``nfft // 2 + 1``.
///
/// Raises
/// ------
/// ValueError
///     As :func:`welch`, and for different lengths.
#[pyfunction]
#[pyo3(
    signature = (x, y, fs = 1.0, nperseg = None, noverlap = None, nfft = None,
                 window = Cow::Borrowed("hann"), detrend = None, scaling = Cow::Borrowed("density")),
    text_signature = "(x, y, fs=1.0, nperseg=None, noverlap=None, nfft=None, window='hann', \
        detrend='constant', scaling='density')"
)]
#[allow(clippy::too_many_arguments)]
pub fn csd<'py>(
    py: Python<'py>,
    x: ArrayIn<'py>,
    y: ArrayIn<'py>,
    fs: f64,
    nperseg: Option<i64>,
    noverlap: Option<i64>,
    nfft: Option<i64>,
    window: Cow<'_, str>,
    detrend: Option<&Bound<'py, PyAny>>,
    scaling: Cow<'_, str>,
) -> PyResult<(F64Array<'py>, Bound<'py, PyArray1<Complex64>>)> {
    let x = arrays::to_vec1("x", &x.as_array())?;
    let y = arrays::to_vec1("y", &y.as_array())?;
    let cfg = config(
        py,
        x.len(),
        fs,
        nperseg,
        noverlap,
        nfft,
        &window,
        detrend,
        &scaling,
    )?;
    let (f, p) = py
        .detach(move || sysid::csd(&x, &y, &cfg))
        .map_err(|e| sysid_error(e, "x", "y"))?;
    Ok((f.into_pyarray(py), p.into_pyarray(py)))
}

/// Magnitude-squared coherence, as ``scipy.signal.coherence``.
///
/// ``Cxy = |Pxy|² / (Pxx Pyy)`` from :func:`welch` and :func:`csd` with the
/// same settings (NaN where an auto-spectrum is zero, as in scipy).
/// Arguments as :func:`csd` (there is no ``scaling``: it cancels).
///
/// Returns
/// -------
/// f, Cxy
///     float64 arrays of length ``nfft // 2 + 1``.
///
/// Raises
/// ------
/// ValueError
///     As :func:`csd`.
#[pyfunction]
#[pyo3(
    signature = (x, y, fs = 1.0, nperseg = None, noverlap = None, nfft = None,
                 window = Cow::Borrowed("hann"), detrend = None),
    text_signature = "(x, y, fs=1.0, nperseg=None, noverlap=None, nfft=None, window='hann', \
        detrend='constant')"
)]
#[allow(clippy::too_many_arguments)]
pub fn coherence<'py>(
    py: Python<'py>,
    x: ArrayIn<'py>,
    y: ArrayIn<'py>,
    fs: f64,
    nperseg: Option<i64>,
    noverlap: Option<i64>,
    nfft: Option<i64>,
    window: Cow<'_, str>,
    detrend: Option<&Bound<'py, PyAny>>,
) -> PyResult<(F64Array<'py>, F64Array<'py>)> {
    let x = arrays::to_vec1("x", &x.as_array())?;
    let y = arrays::to_vec1("y", &y.as_array())?;
    let cfg = config(
        py,
        x.len(),
        fs,
        nperseg,
        noverlap,
        nfft,
        &window,
        detrend,
        "density",
    )?;
    let (f, c) = py
        .detach(move || sysid::coherence(&x, &y, &cfg))
        .map_err(|e| sysid_error(e, "x", "y"))?;
    Ok((f.into_pyarray(py), c.into_pyarray(py)))
}

fn frf_into<'py>(py: Python<'py>, d: &Bound<'py, PyDict>, frf: Frf) -> PyResult<()> {
    d.set_item("freqs", frf.freqs.into_pyarray(py))?;
    d.set_item("h", frf.h.into_pyarray(py))?;
    d.set_item("coherence", frf.coherence.into_pyarray(py))?;
    d.set_item("s_uu", frf.s_uu.into_pyarray(py))?;
    d.set_item("s_yy", frf.s_yy.into_pyarray(py))?;
    d.set_item("s_uy", frf.s_uy.into_pyarray(py))?;
    d.set_item("segments", frf.segments)?;
    Ok(())
}

/// The H1 frequency-response estimate ``S_uy / S_uu`` and its coherence.
///
/// Spectra as :func:`csd` / :func:`welch` (density scaling), so
/// ``h == csd(u, y)[1] / welch(u)[1]`` and ``coherence`` is
/// :func:`coherence` of ``(u, y)``.
///
/// Parameters
/// ----------
/// u, y
///     Input and output, 1-D, equal lengths, finite.
/// fs, nperseg, noverlap, nfft, window, detrend
///     As :func:`welch` (``nperseg`` is required).
///
/// Returns
/// -------
/// frf
///     dict: ``"freqs"`` [Hz], ``"h"`` (complex128), ``"coherence"``,
///     ``"s_uu"``, ``"s_yy"`` (float64), ``"s_uy"`` (complex128) and
///     ``"segments"`` (int, the number of averages).
///
/// Raises
/// ------
/// ValueError
///     As :func:`csd`.
#[pyfunction]
#[pyo3(
    signature = (u, y, fs, nperseg, noverlap = None, nfft = None,
                 window = Cow::Borrowed("hann"), detrend = None),
    text_signature = "(u, y, fs, nperseg, noverlap=None, nfft=None, window='hann', \
        detrend='constant')"
)]
#[allow(clippy::too_many_arguments)]
pub fn h1<'py>(
    py: Python<'py>,
    u: ArrayIn<'py>,
    y: ArrayIn<'py>,
    fs: f64,
    nperseg: i64,
    noverlap: Option<i64>,
    nfft: Option<i64>,
    window: Cow<'_, str>,
    detrend: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let u = arrays::to_vec1("u", &u.as_array())?;
    let y = arrays::to_vec1("y", &y.as_array())?;
    let cfg = config(
        py,
        u.len(),
        fs,
        Some(nperseg),
        noverlap,
        nfft,
        &window,
        detrend,
        "density",
    )?;
    let frf = py
        .detach(move || sysid::h1(&u, &y, &cfg))
        .map_err(|e| sysid_error(e, "u", "y"))?;
    let d = PyDict::new(py);
    frf_into(py, &d, frf)?;
    Ok(d)
}

/// Identify ``J_mot`` and ``b_mot`` from one of the paper's three tests.
///
/// The H1 estimate of ``(u, y)`` (:func:`h1`) and the weighted least-squares
/// fit of the test's model on log gain and phase (SPEC §6, paper §II.C-D),
/// using only bins with coherence ``>= coherence_min`` in
/// ``[f_min, f_max]``; each bin weighted by ``γ̄²/(1 − γ̄²)`` with the
/// coherence averaged over ``2 weight_smoothing + 1`` neighbouring bins.
/// Standard errors from the residuals (corrected for the window's bin-to-bin
/// correlation), 95 % intervals with Student-t quantiles.
///
/// Parameters
/// ----------
/// u, y
///     Input and output of the test, 1-D, equal lengths, sampled at ``fs``:
///     - ``"passive"`` (a): ``M_mot = 0``, driver excitation; ``u = M_tb``,
///       ``y = θ_mot``; model ``1/(J s² + b s)`` (5).
///     - ``"reference"`` (b): ``M_mot = c_ref θ_mot + k_ref ω_mot``, driver
///       excitation; ``u = M_mot`` (the command), ``y = M_tb``; model (6)
///       with the sampled-data corrections (``rate``, ``k_tb``).
///     - ``"motor"`` (c): hands off, motor excitation; ``u = M_mot``,
///       ``y = θ_mot``; model ``−1/(J s² + b s)``, which identifies
///       ``J_mot + J_s`` and ``b_mot + b_s`` below the torsion mode, or with
///       ``wheel`` given ``−1/(J s² + b s + Q(s))``, which identifies
///       ``J_mot``, ``b_mot``.
/// test
///     ``"passive"``, ``"reference"`` or ``"motor"``.
/// fs, nperseg
///     Sampling frequency [Hz] and Welch segment length.
/// noverlap, nfft, window, detrend
///     As :func:`welch`.
/// c_ref, k_ref
///     The reference law of ``"reference"`` [Nm/rad], [Nms/rad] (required
///     there, only used there).
/// rate
///     ``"instantaneous"`` (the drive's ``ω_mot``) or
///     ``"backward_difference"``: how the law of ``"reference"`` got ``ω_mot``.
/// k_tb
///     ``"reference"``: torsion-bar damping of the sampled torque sensor
///     [Nms/rad] (0 neglects its term).
/// wheel
///     ``"motor"``: ``{"j_s", "b_s", "c_tb", "k_tb"}`` of the wheel side.
/// hold
///     ``"sampled"`` (the input is a sampled continuous signal) or ``"zoh"``
///     (a command held for one period); default ``"sampled"`` for
///     ``"passive"``, ``"zoh"`` otherwise.
/// delay_samples
///     Transport delay of a held input [periods].
/// coherence_min, min_bins, f_min, f_max
///     The coherence gate (default 0.95), the fewest bins it must pass
///     (default 10), the band [Hz].
/// criterion
///     ``"gain_phase"`` (Gauss-Newton on log gain and phase) or ``"linear"``.
/// max_iter, weight_smoothing
///     Gauss-Newton iterations; half-width of the coherence smoothing.
///
/// Returns
/// -------
/// fit
///     dict: ``"j_mot"``, ``"b_mot"``, ``"j_mot_ci"``, ``"b_mot_ci"``
///     (95 % intervals ``[lo, hi]``), ``"j_mot_se"``, ``"b_mot_se"``,
///     ``"bins_used"``, ``"covariance"`` (2×2), ``"dof"``,
///     ``"rms_log_gain"``, ``"rms_phase"``, ``"iterations"``; and the H1
///     estimate (the keys of :func:`h1`) with ``"model"`` (the fitted
///     model at every bin, complex128, NaN at 0 Hz), ``"used"`` (bool mask
///     of the bins fitted) and ``"weight"`` (their weights, 0 elsewhere).
///
/// Raises
/// ------
/// ValueError
///     A bad signal or option (named), too few bins passing the gate ("too
///     weak to identify"), or a fit that fails or is not physical.
/// TypeError
///     A wrongly typed argument.
#[pyfunction]
#[pyo3(
    signature = (u, y, test, fs, nperseg, *, noverlap = None, nfft = None,
                 window = Cow::Borrowed("hann"), detrend = None, c_ref = None, k_ref = None,
                 rate = Cow::Borrowed("instantaneous"), k_tb = 0.0, wheel = None, hold = None,
                 delay_samples = 0, coherence_min = 0.95, min_bins = 10, f_min = 0.0,
                 f_max = f64::INFINITY, criterion = Cow::Borrowed("gain_phase"),
                 max_iter = 100, weight_smoothing = 4),
    text_signature = "(u, y, test, fs, nperseg, *, noverlap=None, nfft=None, window='hann', \
        detrend='constant', c_ref=None, k_ref=None, rate='instantaneous', k_tb=0.0, \
        wheel=None, hold=None, delay_samples=0, coherence_min=0.95, min_bins=10, \
        f_min=0.0, f_max=inf, criterion='gain_phase', max_iter=100, weight_smoothing=4)"
)]
#[allow(clippy::too_many_arguments)]
pub fn identify<'py>(
    py: Python<'py>,
    u: ArrayIn<'py>,
    y: ArrayIn<'py>,
    test: Cow<'_, str>,
    fs: f64,
    nperseg: i64,
    noverlap: Option<i64>,
    nfft: Option<i64>,
    window: Cow<'_, str>,
    detrend: Option<&Bound<'py, PyAny>>,
    c_ref: Option<f64>,
    k_ref: Option<f64>,
    rate: Cow<'_, str>,
    k_tb: f64,
    wheel: Option<&Bound<'py, PyAny>>,
    hold: Option<Cow<'_, str>>,
    delay_samples: i64,
    coherence_min: f64,
    min_bins: i64,
    f_min: f64,
    f_max: f64,
    criterion: Cow<'_, str>,
    max_iter: i64,
    weight_smoothing: i64,
) -> PyResult<Bound<'py, PyDict>> {
    let test = TestName::parse(&test)?;
    let reference = match (c_ref, k_ref) {
        (Some(c), Some(k)) => Some((c, k)),
        (None, None) => None,
        (Some(_), None) => return Err(ArgError::new("k_ref", "c_ref needs k_ref").into()),
        (None, Some(_)) => return Err(ArgError::new("c_ref", "k_ref needs c_ref").into()),
    };
    let delay =
        u32::try_from(delay_samples).map_err(|_| ArgError::new("delay_samples", "must be >= 0"))?;
    let model = sy::build_model(
        test,
        &ModelArgs {
            reference,
            rate: sy::parse_rate(&rate)?,
            k_tb,
            wheel: wheel.map(sy::parse_wheel).transpose()?,
            hold: sy::parse_hold(hold.as_deref(), delay)?,
        },
    )?;
    let count = |arg: &'static str, v: i64| {
        usize::try_from(v).map_err(|_| ArgError::new(arg, "must be >= 0"))
    };
    let opts = sy::fit_options(
        coherence_min,
        count("min_bins", min_bins)?,
        f_min,
        f_max,
        sy::parse_criterion(&criterion)?,
        count("max_iter", max_iter)?,
        count("weight_smoothing", weight_smoothing)?,
    )?;
    let u = arrays::to_vec1("u", &u.as_array())?;
    let y = arrays::to_vec1("y", &y.as_array())?;
    let cfg = config(
        py,
        u.len(),
        fs,
        Some(nperseg),
        noverlap,
        nfft,
        &window,
        detrend,
        "density",
    )?;
    let frf = py
        .detach(|| sysid::h1(&u, &y, &cfg))
        .map_err(|e| sysid_error(e, "u", "y"))?;
    let fit = py
        .detach(|| sysid::fit(&frf, &model, &opts))
        .map_err(|e| sysid_error(e, "u", "y"))?;
    let ts = 1.0 / frf.fs;
    let model_h: Vec<Complex64> = frf
        .freqs
        .iter()
        .map(|&f| {
            if f > 0.0 {
                model.response(fit.j.value, fit.b.value, f, ts)
            } else {
                Complex64::new(f64::NAN, f64::NAN)
            }
        })
        .collect();
    let mut used = vec![false; frf.len()];
    let mut weight = vec![0.0; frf.len()];
    for b in &fit.bins {
        if let Some(slot) = used.get_mut(b.index) {
            *slot = true;
        }
        if let Some(slot) = weight.get_mut(b.index) {
            *slot = b.weight;
        }
    }
    let d = PyDict::new(py);
    d.set_item("j_mot", fit.j.value)?;
    d.set_item("b_mot", fit.b.value)?;
    d.set_item("j_mot_ci", fit.j.ci95.to_vec())?;
    d.set_item("b_mot_ci", fit.b.ci95.to_vec())?;
    d.set_item("j_mot_se", fit.j.std_err)?;
    d.set_item("b_mot_se", fit.b.std_err)?;
    d.set_item("bins_used", fit.bins_used)?;
    let cov = numpy::ndarray::arr2(&fit.covariance);
    d.set_item("covariance", cov.into_pyarray(py))?;
    d.set_item("dof", fit.dof)?;
    d.set_item("rms_log_gain", fit.rms_log_gain)?;
    d.set_item("rms_phase", fit.rms_phase)?;
    d.set_item("iterations", fit.iterations)?;
    frf_into(py, &d, frf)?;
    d.set_item("model", model_h.into_pyarray(py))?;
    d.set_item("used", used.into_pyarray(py))?;
    d.set_item("weight", weight.into_pyarray(py))?;
    Ok(d)
}
