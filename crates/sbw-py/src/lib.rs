//! # sbw-py
//!
//! Python bindings of [`sbw_core`] (the haptic feedback control of Chugh et
//! al., ITSC 2018), built with pyo3 + maturin into the `sbw` package
//! (`sbw._sbw` is this extension module). They exist so the Rust
//! implementation can be analysed and verified next to scipy and
//! python-control.
//!
//! Every `#[pyfunction]` here is a thin wrapper: it converts the Python
//! arguments ([`params`], [`arrays`], [`simulate`]), calls a plain Rust
//! function ([`discretize`], [`design`], [`sosfilt`], `sbw_core`), and
//! converts the result back. Bad input becomes `ValueError` / `TypeError`
//! naming the argument or parameter key ([`error::ArgError`]); nothing
//! panics across the boundary. Long loops run with the GIL released
//! (`Python::detach`, pyo3's name for the former `allow_threads`).

use std::borrow::Cow;

use numpy::{AllowTypeChange, IntoPyArray, PyArray2, PyArrayLikeDyn};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use sbw_analysis::sim::Trace;
use sbw_core::params::{Params, PRESETS};
use sbw_core::plant::{self, Config};
use sbw_core::statespace::StateSpace;

pub mod analysis;
pub mod arrays;
pub mod design;
pub mod discretize;
pub mod error;
pub mod params;
mod py_analysis;
mod py_sysid;
pub mod simulate;
pub mod sosfilt;
pub mod sysid;

use error::{one_of, ArgError};

/// The package version (the workspace version of sbw).
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// An array-like input, converted like `numpy.asarray(x, dtype=float)`.
pub(crate) type ArrayIn<'py> = PyArrayLikeDyn<'py, f64, AllowTypeChange>;
/// A float64 matrix output.
type Matrix<'py> = Bound<'py, PyArray2<f64>>;
/// `(A, B, C, D)`.
type Quad<'py> = (Matrix<'py>, Matrix<'py>, Matrix<'py>, Matrix<'py>);

fn state_space_to_py<'py, const N: usize, const M: usize, const P: usize>(
    py: Python<'py>,
    ss: &StateSpace<N, M, P>,
) -> Quad<'py> {
    use arrays::matrix_to_pyarray as np;
    (np(py, &ss.a), np(py, &ss.b), np(py, &ss.c), np(py, &ss.d))
}

pub(crate) fn parse_config(name: &str) -> Result<Config, ArgError> {
    name.parse::<Config>().map_err(|_| {
        let names: Vec<&str> = Config::ALL.iter().map(|c| c.name()).collect();
        ArgError::new(
            "config",
            format!(
                "unknown plant configuration '{name}' (expected {})",
                one_of(&names)
            ),
        )
    })
}

// The doc comments of the `#[pyfunction]`s below are the Python docstrings
// (numpydoc); `python/sbw/_sbw.pyi` carries the same text for IDEs and type
// checkers, and `tests/test_api.py` checks that the two agree.

/// The package version (the sbw Cargo workspace version).
#[pyfunction]
fn version() -> &'static str {
    VERSION
}

/// Names of the built-in parameter presets, for :func:`preset`.
#[pyfunction]
fn presets() -> Vec<&'static str> {
    PRESETS.to_vec()
}

/// A built-in parameter preset as a params dict.
///
/// ``"start"`` is the SPEC §7 starting point: representative plant, arm and
/// reference values (the paper publishes none of its own), torque gains
/// ``K_p,M = 1, K_i,M = 110``, the Fig. 5 position gains
/// ``K_p,θ = 30, K_d,θ = 2``, ``T_s = 1 ms``.
///
/// Raises
/// ------
/// ValueError
///     ``name`` is not one of :func:`presets`.
#[pyfunction]
fn preset<'py>(py: Python<'py>, name: Cow<'_, str>) -> PyResult<Bound<'py, PyDict>> {
    let p = Params::preset(&name).ok_or_else(|| {
        PyValueError::new_err(format!(
            "argument `name`: unknown preset '{name}' (expected {})",
            one_of(PRESETS)
        ))
    })?;
    params::to_dict(py, &p)
}

/// Parse and validate a params dict; raise on the first problem.
///
/// Raises
/// ------
/// TypeError
///     ``params`` (or a nested group) is not a dict, or a value has the wrong
///     type (a ``str``, a ``bool``, a scalar where coefficients are expected);
///     the message names the key.
/// ValueError
///     A key is unknown or missing (the message names the dotted key, e.g.
///     ``gains.torque.ki``), a coefficient list has the wrong length, or a
///     value is out of range: non-finite, a non-positive inertia, stiffness
///     or period, a negative damping or gain, a reference that is not stable
///     or not minimum phase, ``omega_f`` at or above the Nyquist frequency.
///     Range errors name the field, e.g. ``parameter `j_mot` must be > 0``.
#[pyfunction]
fn validate(params: &Bound<'_, PyAny>) -> PyResult<()> {
    params::parse(params).map(|_| ())
}

/// Continuous state space ``(A, B, C, D)`` of the plant (1)-(4).
///
/// State ``x = [θ_s, ω_s, θ_mot, ω_mot]``, torsion-bar torque
/// ``M_tb = c_tb (θ_s − θ_mot) + k_tb (ω_s − ω_mot)`` (3),
/// ``ω̇_s = (M_ext − b_s ω_s − M_tb) / J_w`` and
/// ``ω̇_mot = (M_tb − b_mot ω_mot − M_mot) / J_mot`` (2): a positive motor
/// torque resists a positive wheel motion. Outputs
/// ``y = [M_tb, θ_mot, ω_mot, θ_s, ω_s]``.
///
/// - ``"hands_off"``: ``J_w = J_s``, ``u = [M_ext, M_mot]``.
/// - ``"rigid"``: ``J_w = J_s + J_arm`` (arm rigidly on the wheel, the
///   design worst case), ``u = [M_arm, M_mot]``.
/// - ``"impedance"``: ``J_w = J_s + J_arm`` with the arm impedance (4),
///   ``u = [θ_s,req, ω_s,req, M_mot]``, ``M_arm`` appended to ``y``.
///
/// Returns
/// -------
/// A, B, C, D
///     float64 arrays of shapes ``(4, 4), (4, m), (p, 4), (p, m)``.
///
/// Raises
/// ------
/// ValueError
///     Unknown ``config`` (the message names the argument), or invalid
///     ``params`` (see :func:`validate`).
/// TypeError
///     Wrongly typed ``params`` (see :func:`validate`).
#[pyfunction]
fn plant_state_space<'py>(
    py: Python<'py>,
    params: &Bound<'py, PyAny>,
    config: Cow<'_, str>,
) -> PyResult<Quad<'py>> {
    let config = parse_config(&config)?;
    let p = params::parse(params)?;
    Ok(match config {
        Config::HandsOff => state_space_to_py(py, &plant::hands_off(&p)),
        Config::Rigid => state_space_to_py(py, &plant::rigid(&p)),
        Config::Impedance => state_space_to_py(py, &plant::impedance(&p)),
    })
}

/// Discretise a continuous state space ``(A, B, C, D)`` at sample time ``dt``.
///
/// Any sizes (``A: n×n, B: n×m, C: p×n, D: p×m``, ``n ≥ 1``); array-likes
/// are converted like ``numpy.asarray(x, dtype=float)``. This is the same
/// Rust code the firmware runs on fixed-size matrices.
///
/// Parameters
/// ----------
/// A, B, C, D
///     The continuous model, 2-D, finite.
/// dt
///     Sample time [s], finite and > 0.
/// method
///     ``"zoh"``: exact zero-order hold (Van Loan's block exponential by
///     scaling and squaring; ``C``, ``D`` unchanged), as
///     ``scipy.signal.cont2discrete(method="zoh")``.
///     ``"tustin"``: the bilinear transform, as
///     ``cont2discrete(method="bilinear")``.
/// prewarp
///     Tustin only: pre-warp frequency ``ω₀`` [rad/s] in ``(0, π/dt)``; the
///     discrete response equals the continuous one at ``ω₀``. Equivalent to
///     scipy's bilinear at ``dt_eff = 2 tan(ω₀ dt/2)/ω₀``.
///
/// Returns
/// -------
/// Ad, Bd, Cd, Dd
///     float64 arrays of the same shapes as the inputs.
///
/// Raises
/// ------
/// ValueError
///     A bad shape, a non-finite entry, a bad ``dt``, ``method`` or
///     ``prewarp`` (also: ``prewarp`` with ``method="zoh"``), or a singular
///     ``I − (dt/2) A`` for Tustin. The message names the argument.
#[pyfunction]
#[pyo3(
    name = "discretize",
    signature = (A, B, C, D, dt, method = Cow::Borrowed("zoh"), prewarp = None),
    text_signature = "(A, B, C, D, dt, method='zoh', prewarp=None)"
)]
#[allow(non_snake_case)] // the control-theory names, as python-control spells them
#[allow(clippy::too_many_arguments)]
fn discretize_py<'py>(
    py: Python<'py>,
    A: ArrayIn<'py>,
    B: ArrayIn<'py>,
    C: ArrayIn<'py>,
    D: ArrayIn<'py>,
    dt: f64,
    method: Cow<'_, str>,
    prewarp: Option<f64>,
) -> PyResult<Quad<'py>> {
    let method: discretize::Method = method.parse()?;
    let ss = discretize::DynSs {
        a: arrays::to_dmatrix("A", &A.as_array())?,
        b: arrays::to_dmatrix("B", &B.as_array())?,
        c: arrays::to_dmatrix("C", &C.as_array())?,
        d: arrays::to_dmatrix("D", &D.as_array())?,
    };
    let out = py.detach(move || discretize::discretize(&ss, dt, method, prewarp))?;
    use arrays::matrix_to_pyarray as np;
    Ok((
        np(py, &out.a),
        np(py, &out.b),
        np(py, &out.c),
        np(py, &out.d),
    ))
}

/// A discrete reference cascade at ``params["ts"]`` in scipy's ``sos`` layout.
///
/// ``"g_ref"`` is ``G_ref`` (7), torsion-bar torque → motor angle;
/// ``"g_ref_inv_f"`` is ``G_ref⁻¹F`` (8), motor angle → reference torsion-bar
/// torque. Each is two biquads from the bilinear transform factor by factor:
/// ``G_ref = (1/c_ref) [z/q_yaw]₁ [ω_pin²/q_pin]₁`` and
/// ``G_ref⁻¹F = c_ref [q_yaw/z]₁ [q_pin ω_f² / ((s² + 2 D_f ω_f s + ω_f²) ω_pin²)]₁``
/// (``[·]₁``: unit DC gain), with ``K = 2/T_s`` for the reference's own
/// factors and the filter denominator pre-warped at ``ω_f``. The overall
/// gain is folded into the first section's numerator, as
/// ``scipy.signal.zpk2sos`` does.
///
/// Returns
/// -------
/// sos
///     float64 array of shape ``(2, 6)``, rows ``[b0, b1, b2, 1, a1, a2]``.
///
/// Raises
/// ------
/// ValueError
///     Unknown ``which`` or invalid ``params``.
/// TypeError
///     Wrongly typed ``params``.
#[pyfunction]
#[pyo3(
    signature = (params, which = Cow::Borrowed("g_ref")),
    text_signature = "(params, which='g_ref')"
)]
fn sos_reference<'py>(
    py: Python<'py>,
    params: &Bound<'py, PyAny>,
    which: Cow<'_, str>,
) -> PyResult<Matrix<'py>> {
    let which: design::ReferenceSos = which.parse()?;
    let p = params::parse(params)?;
    Ok(arrays::rows_to_pyarray(
        py,
        &design::reference_sos(&p, which)?,
    ))
}

/// One filter of the position law (29) at ``params["ts"]`` as an ``sos`` row.
///
/// ``"lowpass"`` is ``F(s) = ω_f² / (s² + 2 D_f ω_f s + ω_f²)`` (8), bilinear
/// pre-warped at ``ω_f``; ``"lowpass_derivative"`` is ``F(s)·s`` and
/// ``"lowpass_second_derivative"`` is ``F(s)·s²``, their numerators mapped
/// with ``K = 2/T_s`` (exact low-frequency slope) and the denominator
/// pre-warped at ``ω_f``.
///
/// Returns
/// -------
/// sos
///     float64 array of shape ``(1, 6)``.
///
/// Raises
/// ------
/// ValueError
///     Unknown ``name`` or invalid ``params``.
/// TypeError
///     Wrongly typed ``params``.
#[pyfunction]
fn sos_filter<'py>(
    py: Python<'py>,
    name: Cow<'_, str>,
    params: &Bound<'py, PyAny>,
) -> PyResult<Matrix<'py>> {
    let name: design::FilterSos = name.parse()?;
    let p = params::parse(params)?;
    Ok(arrays::rows_to_pyarray(
        py,
        &[design::filter_sos(&p, name)?],
    ))
}

/// Filter ``x`` through an ``sos`` cascade in one of sbw's realisations.
///
/// The counterpart of ``scipy.signal.sosfilt(sos, x)`` (zero initial state)
/// running sbw's own per-sample code, with the GIL released.
///
/// Parameters
/// ----------
/// sos
///     ``(n_sections, 6)`` array, rows ``[b0, b1, b2, a0, a1, a2]`` with
///     ``a0 == 1`` exactly, finite.
/// x
///     1-D signal (converted to float64, then to ``dtype``).
/// realisation
///     ``"df2t"`` transposed direct form II, ``"df1"`` direct form I,
///     ``"svf"`` trapezoidal state-variable filter (robust in float32 for
///     poles near ``z = 1``; needs strictly stable sections).
/// dtype
///     ``"float64"`` or ``"float32"``: the arithmetic of the loop and the
///     dtype of the result. In float32 the coefficients are rounded once
///     from the float64 design, as on a single-precision FPU.
///
/// Returns
/// -------
/// y
///     Array like ``x`` of dtype ``dtype``.
///
/// Raises
/// ------
/// ValueError
///     A bad shape, ``a0 != 1``, a non-finite coefficient, an unstable
///     section for ``"svf"``, an unknown ``realisation`` or ``dtype``. The
///     message names the argument.
#[pyfunction]
#[pyo3(
    name = "sosfilt",
    signature = (sos, x, realisation = Cow::Borrowed("df2t"), dtype = Cow::Borrowed("float64")),
    text_signature = "(sos, x, realisation='df2t', dtype='float64')"
)]
fn sosfilt_py<'py>(
    py: Python<'py>,
    sos: ArrayIn<'py>,
    x: ArrayIn<'py>,
    realisation: Cow<'_, str>,
    dtype: Cow<'_, str>,
) -> PyResult<Bound<'py, PyAny>> {
    let realisation: sosfilt::Realisation = realisation.parse()?;
    let precision: sosfilt::Precision = dtype.parse()?;
    let rows = arrays::to_sos_rows("sos", &sos.as_array())?;
    let coeffs = sosfilt::coeffs_from_rows(&rows)?;
    // Copied out of the NumPy buffer: the loop runs without the GIL.
    let x = arrays::to_vec1("x", &x.as_array())?;
    Ok(match precision {
        sosfilt::Precision::F64 => py
            .detach(move || sosfilt::sosfilt::<f64>(&coeffs, realisation, &x))?
            .into_pyarray(py)
            .into_any(),
        sosfilt::Precision::F32 => py
            .detach(move || sosfilt::sosfilt::<f32>(&coeffs, realisation, &x))?
            .into_pyarray(py)
            .into_any(),
    })
}

/// Run the closed loop and return its time series, one value per period.
///
/// One call is one ``sbw simulate`` run, with the CLI's defaults and range
/// checks: the plant in ``config`` stepped in float64 by exact ZOH with
/// ``oversampling`` sub-steps per controller period ``params["ts"]``, the
/// sensors, the control law, an optional one-sample transport delay, the
/// drive's torque limit, and the virtual driver playing ``excitation``. A
/// period reads the sensors at its start, computes the command and holds it
/// over the period. The run takes ``duration / ts`` periods, rounded to the
/// nearest whole number (halves up, as in the CLI), with the GIL released
/// (Ctrl-C is honoured between chunks of 50 000 periods).
///
/// Parameters
/// ----------
/// params
///     A params dict (see :func:`validate`).
/// controller
///     The haptic controllers ``"open"`` (open loop (9); alias
///     ``"open_loop"``), ``"torque"`` (13), ``"position"`` (25), (29), or an
///     identification law: ``"none"`` (motor off), ``"reference"``
///     (``M_mot = c_ref θ_mot + k_ref ω_mot``, with the true ``ω_mot``),
///     ``"motor"`` (the excitation is the motor torque; ``"hands_off"``
///     only).
/// config
///     ``"hands_off"``, ``"rigid"`` or ``"impedance"`` (see
///     :func:`plant_state_space`). The excitation drives ``θ_s,req`` [rad]
///     (and ``ω_s,req``, its exact rate) with ``"impedance"``, ``M_arm`` [Nm]
///     with ``"rigid"``, an external wheel torque [Nm] with ``"hands_off"``,
///     and the motor torque [Nm] with ``controller="motor"``.
/// excitation
///     ``"step"``, ``"sine"``, ``"chirp"``, ``"multisine"`` or ``"noise"``
///     with the CLI's defaults, or a dict ``{"kind": name, field: value, ...}``
///     with that kind's fields, a missing field taking its default (see
///     Notes); unknown keys are rejected.
/// duration
///     Simulated time [s] in ``[0.001, 3600]``.
/// seed
///     ``0 <= seed < 2**64``: seeds the multisine phases, the noise
///     excitation and the sensor noise; a run is deterministic for a seed.
/// oversampling
///     ZOH sub-steps per period, ``1..=1000``; the driver is sampled at
///     every sub-step (``"motor"``: once per period).
/// delay_samples
///     Transport delay between command and actuation, 0 or 1 period.
/// drive_limit
///     The drive's own torque limit [Nm] (> 0) on what reaches the motor.
/// m_max, quantum, rate_max
///     The haptic controllers' output stage: saturation [Nm] (> 0); command
///     quantisation step [Nm], ``None`` or ``0 < quantum <= m_max`` (the
///     rig's is 0.03); torque-rate limit [Nm/s], ``None`` or > 0. The
///     identification laws do not use them.
/// sensors
///     ``"rig"`` (encoder 0.009°, torque sensor 0.01 Nm) or ``"ideal"`` (no
///     quantisation).
/// torque_noise, angle_noise
///     Standard deviations of white sensor noise, added before quantisation:
///     [Nm] in ``[0, 10]``, [rad] in ``[0, 1]``.
/// c_ref, k_ref
///     Required with ``controller="reference"`` and only used there:
///     stiffness [Nm/rad] in ``[0, 1e4]``, damping [Nms/rad] in ``[0, 1e3]``.
/// dtype
///     ``"float64"`` or ``"float32"``: the haptic controller's arithmetic
///     (the world is always float64, and so is the result).
/// limit_cycle
///     The limit-cycle monitor of ``sbw simulate`` (on by default): a
///     sustained oscillation of the command or the measured torque above
///     60 Hz latches a fault (``controller.fault`` = 1) and the command
///     ramps to zero. ``False`` switches it off (a linear comparison).
///
/// Returns
/// -------
/// trace
///     dict of float64 1-D arrays, one value per period: ``"t"``, the period
///     start times [s], and the logged signals as ``"topic.field"``, the
///     MCAP log's channels (see Notes). The arrays are the rows of one
///     C-contiguous 2-D array (views, written in place without a copy).
///
/// Raises
/// ------
/// ValueError
///     An unknown ``controller``, ``config``, ``excitation`` name, excitation
///     key or ``sensors`` / ``dtype`` name; a value out of range; a bad
///     combination (``"motor"`` without ``"hands_off"``, ``"reference"``
///     without ``c_ref`` and ``k_ref``, or these with another controller,
///     ``quantum > m_max``); invalid ``params``. The message names the
///     argument or key.
/// TypeError
///     An argument of the wrong type (e.g. a float ``oversampling``, a
///     ``bool`` where a number belongs), an unknown keyword argument, or
///     wrongly typed ``params``.
///
/// Notes
/// -----
/// Excitations and their fields (CLI defaults in parentheses):
///
/// - ``"step"``: ``amplitude``, ``t0`` [s] in ``[0, 3600]`` (0.5);
/// - ``"sine"``: ``amplitude``, ``hz`` (2);
/// - ``"chirp"``: logarithmic, ``amplitude``, ``f0``, ``f1`` (0.2, 10),
///   ``duration`` of the sweep [s] (the run's), then holding ``f1``;
/// - ``"multisine"``: ``rms``, ``f0``, ``f1`` (0.2, 10), ``tones`` (40, at
///   most 64; log-spaced, seeded phases);
/// - ``"noise"``: seeded Gaussian noise through ``w²/(s + w)²``, ``rms``
///   (stationary), ``cutoff_hz`` (10).
///
/// The default amplitude (or RMS) is 0.05 rad with ``"impedance"``, 0.3 Nm
/// with ``controller="motor"``, 1 Nm otherwise. Amplitudes are limited to
/// ``[-10, 10]``, frequencies [Hz] to ``[0.001, 200]`` with ``f0 <= f1``.
///
/// Logged signals, all at the start of the period:
///
/// - ``measurement.theta_mot``, ``measurement.m_tb``: the sensor readings
///   the law used;
/// - ``command.m_mot``: the command; ``command.m_mot_applied``: what reached
///   the motor this period (after the delay and ``drive_limit``);
/// - ``controller.reference`` (``M_tb,ref`` [Nm] or ``θ_mot,ref`` [rad]),
///   ``controller.error``, ``controller.integrator`` (the integral term
///   after this period's update, i.e. the one the next command uses [Nm]),
///   ``controller.saturated``, ``controller.fault`` (1.0 when the command
///   was limited / a fault is latched): haptic controllers only, 0
///   otherwise;
/// - ``excitation.value``, ``excitation.rate``: the driver's input
///   (``θ_s,req``, ``ω_s,req`` with ``"impedance"``; the rate is 0
///   otherwise); ``excitation.m_arm``: the arm torque [Nm];
/// - ``plant.theta_s``, ``plant.omega_s``, ``plant.theta_mot``,
///   ``plant.omega_mot``, ``plant.m_tb``: the true plant signals.
#[pyfunction]
#[pyo3(
    name = "simulate",
    signature = (
        params, controller, config, excitation, duration, seed = None, *,
        oversampling = None, delay_samples = None, drive_limit = None, m_max = None,
        quantum = None, rate_max = None, sensors = None, torque_noise = None,
        angle_noise = None, c_ref = None, k_ref = None, dtype = None, limit_cycle = None
    ),
    text_signature = "(params, controller, config, excitation, duration, seed=0, *, \
        oversampling=10, delay_samples=0, drive_limit=7.5, m_max=7.5, quantum=None, \
        rate_max=None, sensors='rig', torque_noise=0.0, angle_noise=0.0, c_ref=None, \
        k_ref=None, dtype='float64', limit_cycle=True)"
)]
#[allow(clippy::too_many_arguments)]
fn simulate_py<'py>(
    py: Python<'py>,
    params: &Bound<'py, PyAny>,
    controller: &Bound<'py, PyAny>,
    config: &Bound<'py, PyAny>,
    excitation: &Bound<'py, PyAny>,
    duration: &Bound<'py, PyAny>,
    seed: Option<&Bound<'py, PyAny>>,
    oversampling: Option<&Bound<'py, PyAny>>,
    delay_samples: Option<&Bound<'py, PyAny>>,
    drive_limit: Option<&Bound<'py, PyAny>>,
    m_max: Option<&Bound<'py, PyAny>>,
    quantum: Option<&Bound<'py, PyAny>>,
    rate_max: Option<&Bound<'py, PyAny>>,
    sensors: Option<&Bound<'py, PyAny>>,
    torque_noise: Option<&Bound<'py, PyAny>>,
    angle_noise: Option<&Bound<'py, PyAny>>,
    c_ref: Option<&Bound<'py, PyAny>>,
    k_ref: Option<&Bound<'py, PyAny>>,
    dtype: Option<&Bound<'py, PyAny>>,
    limit_cycle: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let setup = simulate::Setup::parse(
        &simulate::RawArgs {
            params,
            controller,
            config,
            excitation,
            duration,
            seed,
        },
        &simulate::RawOptions {
            oversampling,
            delay_samples,
            drive_limit,
            m_max,
            quantum,
            rate_max,
            sensors,
            torque_noise,
            angle_noise,
            c_ref,
            k_ref,
            dtype,
            limit_cycle,
        },
    )?;
    let table = match setup.precision {
        sosfilt::Precision::F64 => {
            let sim = setup.build::<f64>()?;
            simulate::run_rows(py, sim, setup.periods)?
        }
        sosfilt::Precision::F32 => {
            let sim = setup.build::<f32>()?;
            simulate::run_rows(py, sim, setup.periods)?
        }
    };
    // The arrays are the table's rows (views of one array, no copy).
    let out = PyDict::new(py);
    let names = core::iter::once("t".to_owned()).chain(Trace::names());
    for (i, name) in names.enumerate() {
        out.set_item(name, table.as_any().get_item(i)?)?;
    }
    Ok(out)
}

/// Parse and validate a TOML parameter file's text (the format of
/// ``sbw --params FILE``) into a params dict.
///
/// Raises
/// ------
/// ValueError
///     A TOML syntax error, an unknown or missing key, or an invalid value
///     (the message names it).
#[pyfunction]
fn params_from_toml<'py>(py: Python<'py>, text: Cow<'_, str>) -> PyResult<Bound<'py, PyDict>> {
    let p = Params::from_toml(&text).map_err(|e| PyValueError::new_err(e.to_string()))?;
    params::to_dict(py, &p)
}

/// Native core of the `sbw` package (import `sbw`, not this module).
#[pymodule]
fn _sbw(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", VERSION)?;
    m.add_function(wrap_pyfunction!(version, m)?)?;
    m.add_function(wrap_pyfunction!(presets, m)?)?;
    m.add_function(wrap_pyfunction!(preset, m)?)?;
    m.add_function(wrap_pyfunction!(validate, m)?)?;
    m.add_function(wrap_pyfunction!(plant_state_space, m)?)?;
    m.add_function(wrap_pyfunction!(discretize_py, m)?)?;
    m.add_function(wrap_pyfunction!(sos_reference, m)?)?;
    m.add_function(wrap_pyfunction!(sos_filter, m)?)?;
    m.add_function(wrap_pyfunction!(sosfilt_py, m)?)?;
    m.add_function(wrap_pyfunction!(simulate_py, m)?)?;
    m.add_function(wrap_pyfunction!(params_from_toml, m)?)?;
    m.add_function(wrap_pyfunction!(py_analysis::loop_freqresp, m)?)?;
    m.add_function(wrap_pyfunction!(py_analysis::loop_state_space, m)?)?;
    m.add_function(wrap_pyfunction!(py_analysis::margins, m)?)?;
    m.add_function(wrap_pyfunction!(py_analysis::bandwidth_py, m)?)?;
    m.add_function(wrap_pyfunction!(py_analysis::loop_bandwidth, m)?)?;
    m.add_function(wrap_pyfunction!(py_analysis::haptic_state_space, m)?)?;
    m.add_function(wrap_pyfunction!(py_analysis::tracking, m)?)?;
    m.add_function(wrap_pyfunction!(py_analysis::fig4b, m)?)?;
    m.add_function(wrap_pyfunction!(py_analysis::fig4c, m)?)?;
    m.add_function(wrap_pyfunction!(py_analysis::fig5, m)?)?;
    m.add_function(wrap_pyfunction!(py_analysis::fig6, m)?)?;
    m.add_function(wrap_pyfunction!(py_analysis::targets, m)?)?;
    m.add_function(wrap_pyfunction!(py_sysid::welch, m)?)?;
    m.add_function(wrap_pyfunction!(py_sysid::csd, m)?)?;
    m.add_function(wrap_pyfunction!(py_sysid::coherence, m)?)?;
    m.add_function(wrap_pyfunction!(py_sysid::h1, m)?)?;
    m.add_function(wrap_pyfunction!(py_sysid::identify, m)?)?;
    Ok(())
}
