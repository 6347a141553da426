//! The `#[pyfunction]`s of the linear analysis ([`crate::analysis`]), the
//! figure sweeps ([`sbw_analysis::sweeps`]) and the reproduction targets
//! ([`sbw_analysis::reproduce`]). Their doc comments are the Python
//! docstrings; `python/sbw/_sbw.pyi` carries the same text.

use std::borrow::Cow;

use numpy::{Complex64, IntoPyArray, PyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use sbw_analysis::closedloop::haptic_loop;
use sbw_analysis::margins::Margins;
use sbw_analysis::sweeps;
use sbw_analysis::{bandwidth, Arm, Domain, Lti};
use sbw_core::control::Kind;

use crate::analysis::{self as an, analysis_error, Setting};
use crate::arrays;
use crate::error::ArgError;
use crate::params;
use crate::ArrayIn;

/// `(A, B, C, D, dt)`.
type Ss<'py> = (
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
    Option<f64>,
);

fn delay_arg(d: i64) -> Result<u32, ArgError> {
    u32::try_from(d).map_err(|_| ArgError::new("delay_samples", "must be >= 0"))
}

fn lti_to_py<'py>(py: Python<'py>, l: &Lti) -> Ss<'py> {
    use arrays::matrix_to_pyarray as np;
    (np(py, &l.a), np(py, &l.b), np(py, &l.c), np(py, &l.d), l.dt)
}

fn margins_dict<'py>(py: Python<'py>, s: &Setting, m: &Margins) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("name", s.name.name())?;
    d.set_item("arm", s.arm.name())?;
    d.set_item("domain", s.domain.name())?;
    d.set_item("delay_samples", s.delay_samples)?;
    d.set_item("pm_deg", m.pm_deg)?;
    d.set_item("gm_upper_db", m.gm_upper_db)?;
    d.set_item("gm_lower_db", m.gm_lower_db)?;
    d.set_item("crossover_hz", m.crossover_hz)?;
    d.set_item("stable", m.stable)?;
    let crossings = PyList::empty(py);
    for c in &m.crossings {
        let e = PyDict::new(py);
        e.set_item("hz", c.hz)?;
        e.set_item("pm_deg", c.pm_deg)?;
        e.set_item("phase_deg", c.phase_deg)?;
        e.set_item("delay_margin_s", c.delay_margin_s)?;
        crossings.append(e)?;
    }
    d.set_item("crossings", crossings)?;
    d.set_item("delay_margin_s", m.delay_margin_s)?;
    d.set_item("gm_upper_hz", m.gm_upper_hz)?;
    d.set_item("gm_lower_hz", m.gm_lower_hz)?;
    d.set_item("closed_loop_unstable", m.closed_loop_unstable)?;
    let phase = PyList::empty(py);
    for c in &m.phase_crossings {
        let e = PyDict::new(py);
        e.set_item("hz", c.hz)?;
        e.set_item("gm_db", c.gm_db)?;
        e.set_item("direction", c.direction)?;
        phase.append(e)?;
    }
    d.set_item("phase_crossings", phase)?;
    match m.nyquist {
        Some(n) => {
            let e = PyDict::new(py);
            e.set_item("encirclements", n.encirclements)?;
            e.set_item("open_loop_unstable", n.open_loop_unstable)?;
            e.set_item("poles_at_origin", n.poles_at_origin)?;
            e.set_item("predicted_unstable", n.predicted_unstable)?;
            d.set_item("nyquist", e)?;
        }
        None => d.set_item("nyquist", py.None())?,
    }
    Ok(d)
}

/// Frequency response of a loop transfer function of SPEC §5.
///
/// The characteristic equation of every loop is ``1 + L = 0``: ``L`` is the
/// return ratio broken at the motor-torque command.
///
/// Parameters
/// ----------
/// params
///     A params dict (see :func:`validate`).
/// loop
///     ``"L_O"`` (12), ``"L_in_M"`` (20), ``"L_o_M"`` (22), ``"L_in_theta"``
///     (35), ``"L_o_theta"`` (37), or the contact loop ``L_d`` (24) of one
///     controller: ``"L_d_open_loop"``, ``"L_d_torque"``, ``"L_d_position"``
///     (continuous only).
/// arm
///     ``"none"`` (hands off, ``J_w = J_s``) or ``"rigid"``
///     (``J_w = J_s + J_arm``).
/// omega
///     Frequencies [rad/s], any shape, finite.
/// domain
///     ``"continuous"`` (``s = jω``, the design) or ``"discrete"``
///     (``z = e^{jωT_s}``: ZOH plant, the controller as the firmware
///     realises it).
/// delay_samples
///     Samples of command delay ``z^-n`` (discrete only), ``0..=16``.
///
/// Returns
/// -------
/// L
///     complex128 array of the shape of ``omega``.
///
/// Raises
/// ------
/// ValueError
///     An unknown name, a delay in the continuous domain, a frequency at a
///     pole or non-finite, invalid ``params``. The message names the argument.
#[pyfunction]
#[pyo3(
    signature = (params, r#loop, arm, omega, domain = Cow::Borrowed("continuous"), delay_samples = 0),
    text_signature = "(params, loop, arm, omega, domain='continuous', delay_samples=0)"
)]
pub fn loop_freqresp<'py>(
    py: Python<'py>,
    params: &Bound<'py, PyAny>,
    r#loop: Cow<'_, str>,
    arm: Cow<'_, str>,
    omega: ArrayIn<'py>,
    domain: Cow<'_, str>,
    delay_samples: i64,
) -> PyResult<Bound<'py, PyAny>> {
    let s = Setting::parse(&r#loop, &arm, &domain, delay_arg(delay_samples)?)?;
    let p = params::parse(params)?;
    let (w, shape) = arrays::to_vec_finite("omega", &omega.as_array())?;
    let values: Vec<Complex64> = py.detach(move || -> PyResult<_> {
        let l = s.system(&p).map_err(analysis_error)?;
        Ok(an::freqresp(&l, &w)?)
    })?;
    Ok(arrays::complex_to_pyarray(py, values, &shape)?.into_any())
}

/// A loop transfer function of SPEC §5 as a SISO state space.
///
/// The same model :func:`loop_freqresp` and :func:`margins` evaluate, as the
/// interconnection of the plant and the controller parts (no cancelled
/// states: ``L_in_M`` uses the 3-state torque channel). Arguments as in
/// :func:`loop_freqresp`.
///
/// Returns
/// -------
/// A, B, C, D, dt
///     float64 arrays of shapes ``(n, n), (n, 1), (1, n), (1, 1)`` and the
///     sample time [s] (``None`` for ``domain="continuous"``).
///
/// Raises
/// ------
/// ValueError
///     As :func:`loop_freqresp`.
#[pyfunction]
#[pyo3(
    signature = (params, r#loop, arm, domain = Cow::Borrowed("continuous"), delay_samples = 0),
    text_signature = "(params, loop, arm, domain='continuous', delay_samples=0)"
)]
pub fn loop_state_space<'py>(
    py: Python<'py>,
    params: &Bound<'py, PyAny>,
    r#loop: Cow<'_, str>,
    arm: Cow<'_, str>,
    domain: Cow<'_, str>,
    delay_samples: i64,
) -> PyResult<Ss<'py>> {
    let s = Setting::parse(&r#loop, &arm, &domain, delay_arg(delay_samples)?)?;
    let p = params::parse(params)?;
    let l = py.detach(move || s.system(&p)).map_err(analysis_error)?;
    Ok(lti_to_py(py, &l))
}

/// Stability margins of a loop of SPEC §5, as ``sbw analyze --json``.
///
/// Definitions (SPEC §5): the phase margin of a gain crossover
/// (``|L| = 1``) is ``180° − |∠L|`` with ``∠L`` in ``(−180°, 180°]``; the
/// loop's is the smallest over all crossovers (the one python-control's
/// ``stability_margins`` reports, up to its sign). Gain margins
/// ``−20 log10 |L|`` over the phase crossovers (``∠L = 180°``): the upper
/// one is the smallest positive, the lower one the negative closest to
/// 0 dB. Stability is from the closed-loop eigenvalues, never from margins.
/// Arguments as in :func:`loop_freqresp`.
///
/// Returns
/// -------
/// margins
///     dict with the keys of the JSON loop objects ``name``, ``arm``,
///     ``domain``, ``delay_samples``, ``pm_deg``, ``gm_upper_db``,
///     ``gm_lower_db``, ``crossover_hz``, ``stable``, ``crossings`` (a list
///     of ``{"hz", "pm_deg", "phase_deg", "delay_margin_s"}``), and
///     ``delay_margin_s`` (smallest over crossovers, stable loops only)
///     [s], ``gm_upper_hz``, ``gm_lower_hz``, ``closed_loop_unstable`` (the
///     number of unstable closed-loop eigenvalues), ``phase_crossings`` (a
///     list of ``{"hz", "gm_db", "direction"}``) and ``nyquist`` (the
///     Nyquist count ``{"encirclements", "open_loop_unstable",
///     "poles_at_origin", "predicted_unstable"}``, ``None`` where it cannot
///     be formed). A margin that does not exist (no crossover: infinite) is
///     ``None``.
///
/// Raises
/// ------
/// ValueError
///     As :func:`loop_freqresp`.
#[pyfunction]
#[pyo3(
    signature = (params, r#loop, arm, domain = Cow::Borrowed("continuous"), delay_samples = 0),
    text_signature = "(params, loop, arm, domain='continuous', delay_samples=0)"
)]
pub fn margins<'py>(
    py: Python<'py>,
    params: &Bound<'py, PyAny>,
    r#loop: Cow<'_, str>,
    arm: Cow<'_, str>,
    domain: Cow<'_, str>,
    delay_samples: i64,
) -> PyResult<Bound<'py, PyDict>> {
    let s = Setting::parse(&r#loop, &arm, &domain, delay_arg(delay_samples)?)?;
    let p = params::parse(params)?;
    let m = py.detach(move || s.margins(&p)).map_err(analysis_error)?;
    margins_dict(py, &s, &m)
}

/// Closed-loop bandwidth of a controller [Hz] (SPEC §5).
///
/// The first frequency where ``|T(jω)|`` drops below ``|T(0)|/√2`` with
/// ``T = L/(1 + L)`` of the controller's inner loop: ``L_in_M`` (20) for
/// ``"torque"``, ``L_in_theta`` (35) for ``"position"``. (python-control's
/// ``bandwidth(T, dbdrop)`` with ``dbdrop = 20 log10(1/√2)`` is the same.)
///
/// Parameters
/// ----------
/// params
///     A params dict.
/// controller
///     ``"torque"`` or ``"position"``.
/// arm, domain, delay_samples
///     As in :func:`loop_freqresp`.
///
/// Returns
/// -------
/// bandwidth
///     [Hz], or ``None`` where ``|T|`` never drops by 3 dB (below the
///     Nyquist frequency when discrete).
///
/// Raises
/// ------
/// ValueError
///     An unknown name or invalid ``params``.
#[pyfunction]
#[pyo3(
    name = "bandwidth",
    signature = (params, controller, arm, domain = Cow::Borrowed("continuous"), delay_samples = 0),
    text_signature = "(params, controller, arm, domain='continuous', delay_samples=0)"
)]
pub fn bandwidth_py(
    py: Python<'_>,
    params: &Bound<'_, PyAny>,
    controller: Cow<'_, str>,
    arm: Cow<'_, str>,
    domain: Cow<'_, str>,
    delay_samples: i64,
) -> PyResult<Option<f64>> {
    let c = an::parse_bandwidth_controller(&controller)?;
    let arm = an::parse_arm(&arm)?;
    let domain = an::parse_domain(&domain)?;
    let d = delay_arg(delay_samples)?;
    an::check_delay(domain, d)?;
    let p = params::parse(params)?;
    let b = py
        .detach(move || bandwidth::controller_bandwidth(&p, c, arm, domain, d))
        .map_err(analysis_error)?;
    Ok(b.hz)
}

/// Closed-loop bandwidth [Hz] of any loop of :func:`loop_freqresp`.
///
/// As :func:`bandwidth`, for ``T = L/(1 + L)`` of the loop named.
///
/// Returns
/// -------
/// bandwidth
///     [Hz] or ``None``.
///
/// Raises
/// ------
/// ValueError
///     As :func:`loop_freqresp`.
#[pyfunction]
#[pyo3(
    signature = (params, r#loop, arm, domain = Cow::Borrowed("continuous"), delay_samples = 0),
    text_signature = "(params, loop, arm, domain='continuous', delay_samples=0)"
)]
pub fn loop_bandwidth(
    py: Python<'_>,
    params: &Bound<'_, PyAny>,
    r#loop: Cow<'_, str>,
    arm: Cow<'_, str>,
    domain: Cow<'_, str>,
    delay_samples: i64,
) -> PyResult<Option<f64>> {
    let s = Setting::parse(&r#loop, &arm, &domain, delay_arg(delay_samples)?)?;
    let p = params::parse(params)?;
    py.detach(move || s.bandwidth_hz(&p))
        .map_err(analysis_error)
}

fn kind_setting(
    controller: &str,
    arm: &str,
    domain: &str,
    delay_samples: i64,
) -> Result<(Kind, Arm, Domain, u32), ArgError> {
    let k = an::parse_kind(controller)?;
    let arm = an::parse_arm(arm)?;
    let domain = an::parse_domain(domain)?;
    let d = delay_arg(delay_samples)?;
    an::check_delay(domain, d)?;
    Ok((k, arm, domain, d))
}

/// The full haptic closed loop of one controller as a state space.
///
/// The plant of ``arm`` closed by the controller (reference and law,
/// SPEC §4), input ``M_arm`` (hands off: the external wheel torque),
/// outputs ``[M_tb, θ_mot, ω_mot, θ_s, ω_s, r]`` with ``r`` the reference
/// signal (``M_tb,ref`` [Nm] for ``"open_loop"`` and ``"torque"``,
/// ``θ_mot,ref`` [rad] for ``"position"``). Its eigenvalues are the roots
/// of ``1 + L = 0`` of ``L_O``, ``L_o_M``, ``L_o_theta`` respectively.
///
/// Parameters
/// ----------
/// params
///     A params dict.
/// controller
///     ``"open_loop"`` (alias ``"open"``), ``"torque"`` or ``"position"``.
/// arm, domain, delay_samples
///     As in :func:`loop_freqresp`.
///
/// Returns
/// -------
/// A, B, C, D, dt
///     float64 arrays (``B``: one column, ``C``: six rows) and the sample
///     time (``None`` when continuous).
///
/// Raises
/// ------
/// ValueError
///     An unknown name or invalid ``params``.
#[pyfunction]
#[pyo3(
    signature = (params, controller, arm, domain = Cow::Borrowed("continuous"), delay_samples = 0),
    text_signature = "(params, controller, arm, domain='continuous', delay_samples=0)"
)]
pub fn haptic_state_space<'py>(
    py: Python<'py>,
    params: &Bound<'py, PyAny>,
    controller: Cow<'_, str>,
    arm: Cow<'_, str>,
    domain: Cow<'_, str>,
    delay_samples: i64,
) -> PyResult<Ss<'py>> {
    let (k, arm, domain, d) = kind_setting(&controller, &arm, &domain, delay_samples)?;
    let p = params::parse(params)?;
    let hl = py
        .detach(move || haptic_loop(&p, k, arm, domain, d))
        .map_err(analysis_error)?;
    Ok(lti_to_py(py, &hl.system))
}

/// Tracking functions of one controller (paper Fig. 6).
///
/// Ratios of two closed-loop responses to the driver's torque ``M_arm``
/// (what an H1 estimate of a driver-excited test measures): the reference
/// haptic function ``M_tb/M_tb,ref`` ((10), (14)) or ``θ_mot/θ_mot,ref``
/// ((26)), and ``θ_mot/M_tb`` ((11), (15), (27)) and ``ω_mot/M_tb``.
///
/// Parameters
/// ----------
/// params
///     A params dict.
/// controller
///     ``"open_loop"`` (alias ``"open"``), ``"torque"`` or ``"position"``.
/// arm
///     ``"none"`` or ``"rigid"``.
/// omega
///     Frequencies [rad/s], 1-D, finite.
/// domain, delay_samples
///     As in :func:`loop_freqresp`.
///
/// Returns
/// -------
/// tracking
///     dict of complex128 arrays ``"haptic"``, ``"theta_per_m_tb"`` [rad/Nm],
///     ``"omega_per_m_tb"`` [rad/(s Nm)], and ``"stable"`` (bool, from the
///     closed-loop eigenvalues).
///
/// Raises
/// ------
/// ValueError
///     An unknown name, a bad ``omega``, invalid ``params``.
#[pyfunction]
#[pyo3(
    signature = (params, controller, arm, omega, domain = Cow::Borrowed("continuous"), delay_samples = 0),
    text_signature = "(params, controller, arm, omega, domain='continuous', delay_samples=0)"
)]
pub fn tracking<'py>(
    py: Python<'py>,
    params: &Bound<'py, PyAny>,
    controller: Cow<'_, str>,
    arm: Cow<'_, str>,
    omega: ArrayIn<'py>,
    domain: Cow<'_, str>,
    delay_samples: i64,
) -> PyResult<Bound<'py, PyDict>> {
    let (k, arm, domain, d) = kind_setting(&controller, &arm, &domain, delay_samples)?;
    let p = params::parse(params)?;
    let w = arrays::to_vec1("omega", &omega.as_array())?;
    let (stable, [h, th, om]) = py.detach(move || -> PyResult<_> {
        let hl = haptic_loop(&p, k, arm, domain, d).map_err(analysis_error)?;
        Ok((hl.stable, an::tracking(&hl, &w)?))
    })?;
    let out = PyDict::new(py);
    out.set_item("haptic", h.into_pyarray(py))?;
    out.set_item("theta_per_m_tb", th.into_pyarray(py))?;
    out.set_item("omega_per_m_tb", om.into_pyarray(py))?;
    out.set_item("stable", stable)?;
    Ok(out)
}

fn grid(
    arg: &'static str,
    v: Option<ArrayIn<'_>>,
    (a, b, n): (f64, f64, usize),
) -> Result<Vec<f64>, ArgError> {
    match v {
        None => Ok(sweeps::linspace(a, b, n)),
        Some(v) => {
            let x = arrays::to_vec1(arg, &v.as_array())?;
            if !x.iter().all(|v| v.is_finite()) {
                return Err(ArgError::new(
                    arg,
                    "contains non-finite values (NaN or inf)",
                ));
            }
            Ok(x)
        }
    }
}

/// Fig. 4b data: controller bandwidth against the arm inertia.
///
/// Bandwidth [Hz] of ``L_in_M`` (torque) and ``L_in_theta`` (position)
/// closed, continuous, arm rigid, at each ``J_arm`` (the other parameters
/// from ``params``); NaN where it does not exist.
///
/// Parameters
/// ----------
/// params
///     A params dict.
/// j_arm
///     ``J_arm`` values [kg m²], 1-D; default 31 points over 0-0.15 (the
///     grid of ``sbw analyze --sweep fig4b``).
///
/// Returns
/// -------
/// data
///     dict of float64 arrays ``"j_arm"``, ``"torque_bw_hz"``,
///     ``"position_bw_hz"``.
///
/// Raises
/// ------
/// ValueError
///     A bad grid or an invalid parameter set (e.g. a negative ``J_arm``).
#[pyfunction]
#[pyo3(signature = (params, j_arm = None), text_signature = "(params, j_arm=None)")]
pub fn fig4b<'py>(
    py: Python<'py>,
    params: &Bound<'py, PyAny>,
    j_arm: Option<ArrayIn<'py>>,
) -> PyResult<Bound<'py, PyDict>> {
    let p = params::parse(params)?;
    let j = grid("j_arm", j_arm, sweeps::defaults::J_ARM)?;
    let jj = j.clone();
    let [t, q] = py
        .detach(move || sweeps::fig4b(&p, &jj))
        .map_err(analysis_error)?;
    let out = PyDict::new(py);
    out.set_item("j_arm", j.into_pyarray(py))?;
    out.set_item("torque_bw_hz", t.into_pyarray(py))?;
    out.set_item("position_bw_hz", q.into_pyarray(py))?;
    Ok(out)
}

/// Fig. 4c data: contact-stability phase margin against the arm stiffness.
///
/// Phase margin [deg] of ``L_d`` (24) of each controller at each ``c_arm``,
/// with the arm inertia (``"rigid"``) and without (``"none"``); ``inf``
/// without a gain crossover.
///
/// Parameters
/// ----------
/// params
///     A params dict.
/// c_arm
///     ``c_arm`` values [Nm/rad], 1-D; default 21 points over 0-100.
///
/// Returns
/// -------
/// data
///     dict of float64 arrays ``"c_arm"`` and ``"<controller>_pm_<arm>_deg"``
///     for controller ``open_loop``, ``torque``, ``position`` and arm
///     ``none``, ``rigid`` (the columns of ``sbw analyze --sweep fig4c``).
///
/// Raises
/// ------
/// ValueError
///     A bad grid or an invalid parameter set.
#[pyfunction]
#[pyo3(signature = (params, c_arm = None), text_signature = "(params, c_arm=None)")]
pub fn fig4c<'py>(
    py: Python<'py>,
    params: &Bound<'py, PyAny>,
    c_arm: Option<ArrayIn<'py>>,
) -> PyResult<Bound<'py, PyDict>> {
    let p = params::parse(params)?;
    let c = grid("c_arm", c_arm, sweeps::defaults::C_ARM)?;
    let cc = c.clone();
    let pm = py
        .detach(move || sweeps::fig4c(&p, &cc))
        .map_err(analysis_error)?;
    let out = PyDict::new(py);
    out.set_item("c_arm", c.into_pyarray(py))?;
    for (k, per_arm) in Kind::ALL.into_iter().zip(pm) {
        for (arm, v) in Arm::ALL.into_iter().zip(per_arm) {
            out.set_item(
                format!("{}_pm_{}_deg", k.name(), arm.name()),
                v.into_pyarray(py),
            )?;
        }
    }
    Ok(out)
}

/// Fig. 5 data: position-control bandwidth and phase margin over a gain grid.
///
/// ``L_in_theta`` (35), continuous, with ``K_i,θ = K_d2,θ = 0`` and each
/// ``(K_p,θ, K_d,θ)`` of the grid: the closed-loop bandwidth [Hz] (NaN where
/// it does not exist) and the phase margin [deg] (``inf`` without a
/// crossover), without (``"none"``) and with (``"rigid"``) the arm inertia.
///
/// Parameters
/// ----------
/// params
///     A params dict.
/// kp, kd
///     1-D grids [Nm/rad], [Nms/rad]; default 10 points over 10-100 and
///     0.5-5.
///
/// Returns
/// -------
/// data
///     dict: ``"kp"``, ``"kd"`` (1-D) and ``"bw_none_hz"``,
///     ``"bw_rigid_hz"``, ``"pm_none_deg"``, ``"pm_rigid_deg"`` of shape
///     ``(len(kp), len(kd))``.
///
/// Raises
/// ------
/// ValueError
///     A bad grid (e.g. a negative gain) or an invalid parameter set.
#[pyfunction]
#[pyo3(signature = (params, kp = None, kd = None), text_signature = "(params, kp=None, kd=None)")]
pub fn fig5<'py>(
    py: Python<'py>,
    params: &Bound<'py, PyAny>,
    kp: Option<ArrayIn<'py>>,
    kd: Option<ArrayIn<'py>>,
) -> PyResult<Bound<'py, PyDict>> {
    let p = params::parse(params)?;
    let kp = grid("kp", kp, sweeps::defaults::KP)?;
    let kd = grid("kd", kd, sweeps::defaults::KD)?;
    let (a, b) = (kp.clone(), kd.clone());
    let f = py
        .detach(move || sweeps::fig5(&p, &a, &b))
        .map_err(analysis_error)?;
    let shape = (kp.len(), kd.len());
    let mat = |v: Vec<f64>| -> PyResult<Bound<'py, PyArray2<f64>>> {
        let a = numpy::ndarray::Array2::from_shape_vec(shape, v)
            .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?;
        Ok(a.into_pyarray(py))
    };
    let out = PyDict::new(py);
    let [bn, br] = f.bw_hz;
    let [pn, pr] = f.pm_deg;
    out.set_item("kp", kp.into_pyarray(py))?;
    out.set_item("kd", kd.into_pyarray(py))?;
    out.set_item("bw_none_hz", mat(bn)?)?;
    out.set_item("bw_rigid_hz", mat(br)?)?;
    out.set_item("pm_none_deg", mat(pn)?)?;
    out.set_item("pm_rigid_deg", mat(pr)?)?;
    Ok(out)
}

/// Fig. 6 data: tracking functions of the three controllers and the reference.
///
/// Continuous, at each frequency: :func:`tracking` of ``"open_loop"``,
/// ``"torque"`` and ``"position"``, and the reference ``G_ref`` (7)
/// (``θ_mot/M_tb`` to track) and ``s G_ref`` (``ω_mot/M_tb``).
///
/// Parameters
/// ----------
/// params
///     A params dict.
/// hz
///     Frequencies [Hz], 1-D; default 121 log-spaced points over 0.1-100 Hz.
/// arm
///     ``"rigid"`` (default, as ``sbw analyze --sweep fig6``) or ``"none"``.
///
/// Returns
/// -------
/// data
///     dict: ``"hz"``; ``"g_ref"``, ``"s_g_ref"`` (complex128); and for each
///     of ``"open_loop"``, ``"torque"``, ``"position"`` a dict of complex128
///     arrays ``"haptic"``, ``"theta_per_m_tb"``, ``"omega_per_m_tb"``.
///
/// Raises
/// ------
/// ValueError
///     A bad grid or name, or an invalid parameter set.
#[pyfunction]
#[pyo3(
    signature = (params, hz = None, arm = Cow::Borrowed("rigid")),
    text_signature = "(params, hz=None, arm='rigid')"
)]
pub fn fig6<'py>(
    py: Python<'py>,
    params: &Bound<'py, PyAny>,
    hz: Option<ArrayIn<'py>>,
    arm: Cow<'_, str>,
) -> PyResult<Bound<'py, PyDict>> {
    let arm = an::parse_arm(&arm)?;
    let p = params::parse(params)?;
    let hz = match hz {
        None => {
            let (a, b, n) = sweeps::defaults::HZ;
            sweeps::logspace(a, b, n)
        }
        Some(v) => grid("hz", Some(v), (0.0, 0.0, 0))?,
    };
    let h2 = hz.clone();
    let f = py
        .detach(move || sweeps::fig6(&p, arm, &h2))
        .map_err(analysis_error)?;
    let out = PyDict::new(py);
    out.set_item("hz", hz.into_pyarray(py))?;
    out.set_item("g_ref", f.g_ref.into_pyarray(py))?;
    out.set_item("s_g_ref", f.s_g_ref.into_pyarray(py))?;
    for (k, [h, th, om]) in Kind::ALL.into_iter().zip(f.tracking) {
        let d = PyDict::new(py);
        d.set_item("haptic", h.into_pyarray(py))?;
        d.set_item("theta_per_m_tb", th.into_pyarray(py))?;
        d.set_item("omega_per_m_tb", om.into_pyarray(py))?;
        out.set_item(k.name(), d)?;
    }
    Ok(out)
}

/// The reproduction targets R1-R8 and R10 of SPEC §7 judged on a parameter set.
///
/// The rows of ``sbw analyze``'s reproduction table (the paper's claim,
/// the criterion and its tolerance, what ``params`` gives, the status),
/// R1-R8 judged on the continuous design as the paper's analysis is, R10
/// on the sampled loop with 0 and 1 sample of command delay.
///
/// Returns
/// -------
/// targets
///     list of dicts ``{"id", "paper", "criterion", "tolerance",
///     "reproduced", "status", "met", "passed", "checks", "why_not"}``:
///     ``status`` is ``"met"``, ``"partly met"`` or ``"not met"``,
///     ``passed`` of ``checks`` parts hold, ``why_not`` lists the others
///     with their residuals.
///
/// Raises
/// ------
/// ValueError
///     Invalid ``params``.
#[pyfunction]
pub fn targets<'py>(py: Python<'py>, params: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyList>> {
    let p = params::parse(params)?;
    let rows = py
        .detach(move || sbw_analysis::reproduce::targets(&p))
        .map_err(analysis_error)?;
    let out = PyList::empty(py);
    for t in rows {
        let d = PyDict::new(py);
        d.set_item("id", t.id)?;
        d.set_item("paper", t.paper)?;
        d.set_item("criterion", t.criterion)?;
        d.set_item("tolerance", t.tolerance)?;
        d.set_item("reproduced", t.reproduced)?;
        d.set_item("status", t.status.name())?;
        d.set_item("met", t.met)?;
        d.set_item("passed", t.passed)?;
        d.set_item("checks", t.checks)?;
        d.set_item("why_not", t.why_not)?;
        out.append(d)?;
    }
    Ok(out)
}
