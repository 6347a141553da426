"""Native core of the ``sbw`` package (import ``sbw``, not this module).

Type stubs, written by hand and checked against the extension with
``python -m mypy.stubtest sbw``.
"""

from typing import Any, Literal, overload

import numpy as np
import numpy.typing as npt

from sbw._types import ExcitationDict, ParamsDict

_F64 = npt.NDArray[np.float64]
_F32 = npt.NDArray[np.float32]
_Config = Literal["hands_off", "rigid", "impedance"]
_Method = Literal["zoh", "tustin"]
_Reference = Literal["g_ref", "g_ref_inv_f"]
_Filter = Literal["lowpass", "lowpass_derivative", "lowpass_second_derivative"]
_Realisation = Literal["df2t", "df1", "svf"]
_Controller = Literal["open", "open_loop", "torque", "position", "none", "reference", "motor"]
_Excitation = Literal["step", "sine", "chirp", "multisine", "noise"]
_Sensors = Literal["rig", "ideal"]
_C128 = npt.NDArray[np.complex128]
_Loop = Literal[
    "L_O",
    "L_in_M",
    "L_o_M",
    "L_in_theta",
    "L_o_theta",
    "L_d_open_loop",
    "L_d_torque",
    "L_d_position",
]
_Arm = Literal["none", "rigid"]
_Domain = Literal["continuous", "discrete"]
_Haptic = Literal["open", "open_loop", "torque", "position"]
_Window = Literal["hann", "boxcar"]
_Detrend = Literal["constant", "linear", False]

__all__ = [
    "__version__",
    "version",
    "presets",
    "preset",
    "validate",
    "plant_state_space",
    "discretize",
    "sos_reference",
    "sos_filter",
    "sosfilt",
    "simulate",
    "params_from_toml",
    "loop_freqresp",
    "loop_state_space",
    "margins",
    "bandwidth",
    "loop_bandwidth",
    "haptic_state_space",
    "tracking",
    "fig4b",
    "fig4c",
    "fig5",
    "fig6",
    "welch",
    "csd",
    "coherence",
    "h1",
    "identify",
    "targets",
]

__version__: str
"""The package version (the sbw Cargo workspace version)."""

def version() -> str:
    """The package version (the sbw Cargo workspace version)."""

def presets() -> list[str]:
    """Names of the built-in parameter presets, for :func:`preset`."""

def preset(name: str) -> ParamsDict:
    """A built-in parameter preset as a params dict.

    ``"start"`` is the SPEC §7 starting point: representative plant, arm and
    reference values (the paper publishes none of its own), torque gains
    ``K_p,M = 1, K_i,M = 110``, the Fig. 5 position gains
    ``K_p,θ = 30, K_d,θ = 2``, ``T_s = 1 ms``.

    Raises
    ------
    ValueError
        ``name`` is not one of :func:`presets`.
    """

def validate(params: ParamsDict) -> None:
    """Parse and validate a params dict; raise on the first problem.

    Raises
    ------
    TypeError
        ``params`` (or a nested group) is not a dict, or a value has the wrong
        type (a ``str``, a ``bool``, a scalar where coefficients are expected);
        the message names the key.
    ValueError
        A key is unknown or missing (the message names the dotted key, e.g.
        ``gains.torque.ki``), a coefficient list has the wrong length, or a
        value is out of range: non-finite, a non-positive inertia, stiffness
        or period, a negative damping or gain, a reference that is not stable
        or not minimum phase, ``omega_f`` at or above the Nyquist frequency.
        Range errors name the field, e.g. ``parameter `j_mot` must be > 0``.
    """

def plant_state_space(params: ParamsDict, config: _Config) -> tuple[_F64, _F64, _F64, _F64]:
    """Continuous state space ``(A, B, C, D)`` of the plant (1)-(4).

    State ``x = [θ_s, ω_s, θ_mot, ω_mot]``, torsion-bar torque
    ``M_tb = c_tb (θ_s − θ_mot) + k_tb (ω_s − ω_mot)`` (3),
    ``ω̇_s = (M_ext − b_s ω_s − M_tb) / J_w`` and
    ``ω̇_mot = (M_tb − b_mot ω_mot − M_mot) / J_mot`` (2): a positive motor
    torque resists a positive wheel motion. Outputs
    ``y = [M_tb, θ_mot, ω_mot, θ_s, ω_s]``.

    - ``"hands_off"``: ``J_w = J_s``, ``u = [M_ext, M_mot]``.
    - ``"rigid"``: ``J_w = J_s + J_arm`` (arm rigidly on the wheel, the
      design worst case), ``u = [M_arm, M_mot]``.
    - ``"impedance"``: ``J_w = J_s + J_arm`` with the arm impedance (4),
      ``u = [θ_s,req, ω_s,req, M_mot]``, ``M_arm`` appended to ``y``.

    Returns
    -------
    A, B, C, D
        float64 arrays of shapes ``(4, 4), (4, m), (p, 4), (p, m)``.

    Raises
    ------
    ValueError
        Unknown ``config`` (the message names the argument), or invalid
        ``params`` (see :func:`validate`).
    TypeError
        Wrongly typed ``params`` (see :func:`validate`).
    """

def discretize(
    A: npt.ArrayLike,
    B: npt.ArrayLike,
    C: npt.ArrayLike,
    D: npt.ArrayLike,
    dt: float,
    method: _Method = "zoh",
    prewarp: float | None = None,
) -> tuple[_F64, _F64, _F64, _F64]:
    """Discretise a continuous state space ``(A, B, C, D)`` at sample time ``dt``.

    Any sizes (``A: n×n, B: n×m, C: p×n, D: p×m``, ``n ≥ 1``); array-likes
    are converted like ``numpy.asarray(x, dtype=float)``. This is the same
    Rust code the firmware runs on fixed-size matrices.

    Parameters
    ----------
    A, B, C, D
        The continuous model, 2-D, finite.
    dt
        Sample time [s], finite and > 0.
    method
        ``"zoh"``: exact zero-order hold (Van Loan's block exponential by
        scaling and squaring; ``C``, ``D`` unchanged), as
        ``scipy.signal.cont2discrete(method="zoh")``.
        ``"tustin"``: the bilinear transform, as
        ``cont2discrete(method="bilinear")``.
    prewarp
        Tustin only: pre-warp frequency ``ω₀`` [rad/s] in ``(0, π/dt)``; the
        discrete response equals the continuous one at ``ω₀``. Equivalent to
        scipy's bilinear at ``dt_eff = 2 tan(ω₀ dt/2)/ω₀``.

    Returns
    -------
    Ad, Bd, Cd, Dd
        float64 arrays of the same shapes as the inputs.

    Raises
    ------
    ValueError
        A bad shape, a non-finite entry, a bad ``dt``, ``method`` or
        ``prewarp`` (also: ``prewarp`` with ``method="zoh"``), or a singular
        ``I − (dt/2) A`` for Tustin. The message names the argument.
    """

def sos_reference(params: ParamsDict, which: _Reference = "g_ref") -> _F64:
    """A discrete reference cascade at ``params["ts"]`` in scipy's ``sos`` layout.

    ``"g_ref"`` is ``G_ref`` (7), torsion-bar torque → motor angle;
    ``"g_ref_inv_f"`` is ``G_ref⁻¹F`` (8), motor angle → reference torsion-bar
    torque. Each is two biquads from the bilinear transform factor by factor:
    ``G_ref = (1/c_ref) [z/q_yaw]₁ [ω_pin²/q_pin]₁`` and
    ``G_ref⁻¹F = c_ref [q_yaw/z]₁ [q_pin ω_f² / ((s² + 2 D_f ω_f s + ω_f²) ω_pin²)]₁``
    (``[·]₁``: unit DC gain), with ``K = 2/T_s`` for the reference's own
    factors and the filter denominator pre-warped at ``ω_f``. The overall
    gain is folded into the first section's numerator, as
    ``scipy.signal.zpk2sos`` does.

    Returns
    -------
    sos
        float64 array of shape ``(2, 6)``, rows ``[b0, b1, b2, 1, a1, a2]``.

    Raises
    ------
    ValueError
        Unknown ``which`` or invalid ``params``.
    TypeError
        Wrongly typed ``params``.
    """

def sos_filter(name: _Filter, params: ParamsDict) -> _F64:
    """One filter of the position law (29) at ``params["ts"]`` as an ``sos`` row.

    ``"lowpass"`` is ``F(s) = ω_f² / (s² + 2 D_f ω_f s + ω_f²)`` (8), bilinear
    pre-warped at ``ω_f``; ``"lowpass_derivative"`` is ``F(s)·s`` and
    ``"lowpass_second_derivative"`` is ``F(s)·s²``, their numerators mapped
    with ``K = 2/T_s`` (exact low-frequency slope) and the denominator
    pre-warped at ``ω_f``.

    Returns
    -------
    sos
        float64 array of shape ``(1, 6)``.

    Raises
    ------
    ValueError
        Unknown ``name`` or invalid ``params``.
    TypeError
        Wrongly typed ``params``.
    """

@overload
def sosfilt(
    sos: npt.ArrayLike,
    x: npt.ArrayLike,
    realisation: _Realisation = "df2t",
    dtype: Literal["float64"] = "float64",
) -> _F64:
    """Filter ``x`` through an ``sos`` cascade in one of sbw's realisations.

    The counterpart of ``scipy.signal.sosfilt(sos, x)`` (zero initial state)
    running sbw's own per-sample code, with the GIL released.

    Parameters
    ----------
    sos
        ``(n_sections, 6)`` array, rows ``[b0, b1, b2, a0, a1, a2]`` with
        ``a0 == 1`` exactly, finite.
    x
        1-D signal (converted to float64, then to ``dtype``).
    realisation
        ``"df2t"`` transposed direct form II, ``"df1"`` direct form I,
        ``"svf"`` trapezoidal state-variable filter (robust in float32 for
        poles near ``z = 1``; needs strictly stable sections).
    dtype
        ``"float64"`` or ``"float32"``: the arithmetic of the loop and the
        dtype of the result. In float32 the coefficients are rounded once
        from the float64 design, as on a single-precision FPU.

    Returns
    -------
    y
        Array like ``x`` of dtype ``dtype``.

    Raises
    ------
    ValueError
        A bad shape, ``a0 != 1``, a non-finite coefficient, an unstable
        section for ``"svf"``, an unknown ``realisation`` or ``dtype``. The
        message names the argument.
    """

@overload
def sosfilt(
    sos: npt.ArrayLike,
    x: npt.ArrayLike,
    realisation: _Realisation,
    dtype: Literal["float32"],
) -> _F32: ...
@overload
def sosfilt(
    sos: npt.ArrayLike,
    x: npt.ArrayLike,
    realisation: _Realisation = "df2t",
    *,
    dtype: Literal["float32"],
) -> _F32: ...

def simulate(
    params: ParamsDict,
    controller: _Controller,
    config: _Config,
    excitation: _Excitation | ExcitationDict,
    duration: float,
    seed: int = 0,
    *,
    oversampling: int = 10,
    delay_samples: int = 0,
    drive_limit: float = 7.5,
    m_max: float = 7.5,
    quantum: float | None = None,
    rate_max: float | None = None,
    sensors: _Sensors = "rig",
    torque_noise: float = 0.0,
    angle_noise: float = 0.0,
    c_ref: float | None = None,
    k_ref: float | None = None,
    dtype: Literal["float64", "float32"] = "float64",
    limit_cycle: bool = True,
) -> dict[str, _F64]:
    """Run the closed loop and return its time series, one value per period.

    One call is one ``sbw simulate`` run, with the CLI's defaults and range
    checks: the plant in ``config`` stepped in float64 by exact ZOH with
    ``oversampling`` sub-steps per controller period ``params["ts"]``, the
    sensors, the control law, an optional one-sample transport delay, the
    drive's torque limit, and the virtual driver playing ``excitation``. A
    period reads the sensors at its start, computes the command and holds it
    over the period. The run takes ``duration / ts`` periods, rounded to the
    nearest whole number (halves up, as in the CLI), with the GIL released
    (Ctrl-C is honoured between chunks of 50 000 periods).

    Parameters
    ----------
    params
        A params dict (see :func:`validate`).
    controller
        The haptic controllers ``"open"`` (open loop (9); alias
        ``"open_loop"``), ``"torque"`` (13), ``"position"`` (25), (29), or an
        identification law: ``"none"`` (motor off), ``"reference"``
        (``M_mot = c_ref θ_mot + k_ref ω_mot``, with the true ``ω_mot``),
        ``"motor"`` (the excitation is the motor torque; ``"hands_off"``
        only).
    config
        ``"hands_off"``, ``"rigid"`` or ``"impedance"`` (see
        :func:`plant_state_space`). The excitation drives ``θ_s,req`` [rad]
        (and ``ω_s,req``, its exact rate) with ``"impedance"``, ``M_arm`` [Nm]
        with ``"rigid"``, an external wheel torque [Nm] with ``"hands_off"``,
        and the motor torque [Nm] with ``controller="motor"``.
    excitation
        ``"step"``, ``"sine"``, ``"chirp"``, ``"multisine"`` or ``"noise"``
        with the CLI's defaults, or a dict ``{"kind": name, field: value, ...}``
        with that kind's fields, a missing field taking its default (see
        Notes); unknown keys are rejected.
    duration
        Simulated time [s] in ``[0.001, 3600]``.
    seed
        ``0 <= seed < 2**64``: seeds the multisine phases, the noise
        excitation and the sensor noise; a run is deterministic for a seed.
    oversampling
        ZOH sub-steps per period, ``1..=1000``; the driver is sampled at
        every sub-step (``"motor"``: once per period).
    delay_samples
        Transport delay between command and actuation, 0 or 1 period.
    drive_limit
        The drive's own torque limit [Nm] (> 0) on what reaches the motor.
    m_max, quantum, rate_max
        The haptic controllers' output stage: saturation [Nm] (> 0); command
        quantisation step [Nm], ``None`` or ``0 < quantum <= m_max`` (the
        rig's is 0.03); torque-rate limit [Nm/s], ``None`` or > 0. The
        identification laws do not use them.
    sensors
        ``"rig"`` (encoder 0.009°, torque sensor 0.01 Nm) or ``"ideal"`` (no
        quantisation).
    torque_noise, angle_noise
        Standard deviations of white sensor noise, added before quantisation:
        [Nm] in ``[0, 10]``, [rad] in ``[0, 1]``.
    c_ref, k_ref
        Required with ``controller="reference"`` and only used there:
        stiffness [Nm/rad] in ``[0, 1e4]``, damping [Nms/rad] in ``[0, 1e3]``.
    dtype
        ``"float64"`` or ``"float32"``: the haptic controller's arithmetic
        (the world is always float64, and so is the result).
    limit_cycle
        The limit-cycle monitor of ``sbw simulate`` (on by default): a
        sustained oscillation of the command or the measured torque above
        60 Hz latches a fault (``controller.fault`` = 1) and the command
        ramps to zero. ``False`` switches it off (a linear comparison).

    Returns
    -------
    trace
        dict of float64 1-D arrays, one value per period: ``"t"``, the period
        start times [s], and the logged signals as ``"topic.field"``, the
        MCAP log's channels (see Notes). The arrays are the rows of one
        C-contiguous 2-D array (views, written in place without a copy).

    Raises
    ------
    ValueError
        An unknown ``controller``, ``config``, ``excitation`` name, excitation
        key or ``sensors`` / ``dtype`` name; a value out of range; a bad
        combination (``"motor"`` without ``"hands_off"``, ``"reference"``
        without ``c_ref`` and ``k_ref``, or these with another controller,
        ``quantum > m_max``); invalid ``params``. The message names the
        argument or key.
    TypeError
        An argument of the wrong type (e.g. a float ``oversampling``, a
        ``bool`` where a number belongs), an unknown keyword argument, or
        wrongly typed ``params``.

    Notes
    -----
    Excitations and their fields (CLI defaults in parentheses):

    - ``"step"``: ``amplitude``, ``t0`` [s] in ``[0, 3600]`` (0.5);
    - ``"sine"``: ``amplitude``, ``hz`` (2);
    - ``"chirp"``: logarithmic, ``amplitude``, ``f0``, ``f1`` (0.2, 10),
      ``duration`` of the sweep [s] (the run's), then holding ``f1``;
    - ``"multisine"``: ``rms``, ``f0``, ``f1`` (0.2, 10), ``tones`` (40, at
      most 64; log-spaced, seeded phases);
    - ``"noise"``: seeded Gaussian noise through ``w²/(s + w)²``, ``rms``
      (stationary), ``cutoff_hz`` (10).

    The default amplitude (or RMS) is 0.05 rad with ``"impedance"``, 0.3 Nm
    with ``controller="motor"``, 1 Nm otherwise. Amplitudes are limited to
    ``[-10, 10]``, frequencies [Hz] to ``[0.001, 200]`` with ``f0 <= f1``.

    Logged signals, all at the start of the period:

    - ``measurement.theta_mot``, ``measurement.m_tb``: the sensor readings
      the law used;
    - ``command.m_mot``: the command; ``command.m_mot_applied``: what reached
      the motor this period (after the delay and ``drive_limit``);
    - ``controller.reference`` (``M_tb,ref`` [Nm] or ``θ_mot,ref`` [rad]),
      ``controller.error``, ``controller.integrator`` (the integral term
      after this period's update, i.e. the one the next command uses [Nm]),
      ``controller.saturated``, ``controller.fault`` (1.0 when the command
      was limited / a fault is latched): haptic controllers only, 0
      otherwise;
    - ``excitation.value``, ``excitation.rate``: the driver's input
      (``θ_s,req``, ``ω_s,req`` with ``"impedance"``; the rate is 0
      otherwise); ``excitation.m_arm``: the arm torque [Nm];
    - ``plant.theta_s``, ``plant.omega_s``, ``plant.theta_mot``,
      ``plant.omega_mot``, ``plant.m_tb``: the true plant signals.
    """

def params_from_toml(text: str) -> ParamsDict:
    """Parse and validate a TOML parameter file's text (the format of
    ``sbw --params FILE``) into a params dict.

    Raises
    ------
    ValueError
        A TOML syntax error, an unknown or missing key, or an invalid value
        (the message names it).
    """

def loop_freqresp(
    params: ParamsDict,
    loop: _Loop,
    arm: _Arm,
    omega: npt.ArrayLike,
    domain: _Domain = "continuous",
    delay_samples: int = 0,
) -> _C128:
    """Frequency response of a loop transfer function of SPEC §5.

    The characteristic equation of every loop is ``1 + L = 0``: ``L`` is the
    return ratio broken at the motor-torque command.

    Parameters
    ----------
    params
        A params dict (see :func:`validate`).
    loop
        ``"L_O"`` (12), ``"L_in_M"`` (20), ``"L_o_M"`` (22), ``"L_in_theta"``
        (35), ``"L_o_theta"`` (37), or the contact loop ``L_d`` (24) of one
        controller: ``"L_d_open_loop"``, ``"L_d_torque"``, ``"L_d_position"``
        (continuous only).
    arm
        ``"none"`` (hands off, ``J_w = J_s``) or ``"rigid"``
        (``J_w = J_s + J_arm``).
    omega
        Frequencies [rad/s], any shape, finite.
    domain
        ``"continuous"`` (``s = jω``, the design) or ``"discrete"``
        (``z = e^{jωT_s}``: ZOH plant, the controller as the firmware
        realises it).
    delay_samples
        Samples of command delay ``z^-n`` (discrete only), ``0..=16``.

    Returns
    -------
    L
        complex128 array of the shape of ``omega``.

    Raises
    ------
    ValueError
        An unknown name, a delay in the continuous domain, a frequency at a
        pole or non-finite, invalid ``params``. The message names the argument.
    """

def loop_state_space(
    params: ParamsDict,
    loop: _Loop,
    arm: _Arm,
    domain: _Domain = "continuous",
    delay_samples: int = 0,
) -> tuple[_F64, _F64, _F64, _F64, float | None]:
    """A loop transfer function of SPEC §5 as a SISO state space.

    The same model :func:`loop_freqresp` and :func:`margins` evaluate, as the
    interconnection of the plant and the controller parts (no cancelled
    states: ``L_in_M`` uses the 3-state torque channel). Arguments as in
    :func:`loop_freqresp`.

    Returns
    -------
    A, B, C, D, dt
        float64 arrays of shapes ``(n, n), (n, 1), (1, n), (1, 1)`` and the
        sample time [s] (``None`` for ``domain="continuous"``).

    Raises
    ------
    ValueError
        As :func:`loop_freqresp`.
    """

def margins(
    params: ParamsDict,
    loop: _Loop,
    arm: _Arm,
    domain: _Domain = "continuous",
    delay_samples: int = 0,
) -> dict[str, Any]:
    """Stability margins of a loop of SPEC §5, as ``sbw analyze --json``.

    Definitions (SPEC §5): the phase margin of a gain crossover
    (``|L| = 1``) is ``180° − |∠L|`` with ``∠L`` in ``(−180°, 180°]``; the
    loop's is the smallest over all crossovers (the one python-control's
    ``stability_margins`` reports, up to its sign). Gain margins
    ``−20 log10 |L|`` over the phase crossovers (``∠L = 180°``): the upper
    one is the smallest positive, the lower one the negative closest to
    0 dB. Stability is from the closed-loop eigenvalues, never from margins.
    Arguments as in :func:`loop_freqresp`.

    Returns
    -------
    margins
        dict with the keys of the JSON loop objects ``name``, ``arm``,
        ``domain``, ``delay_samples``, ``pm_deg``, ``gm_upper_db``,
        ``gm_lower_db``, ``crossover_hz``, ``stable``, ``crossings`` (a list
        of ``{"hz", "pm_deg", "phase_deg", "delay_margin_s"}``), and
        ``delay_margin_s`` (smallest over crossovers, stable loops only)
        [s], ``gm_upper_hz``, ``gm_lower_hz``, ``closed_loop_unstable`` (the
        number of unstable closed-loop eigenvalues), ``phase_crossings`` (a
        list of ``{"hz", "gm_db", "direction"}``) and ``nyquist`` (the
        Nyquist count ``{"encirclements", "open_loop_unstable",
        "poles_at_origin", "predicted_unstable"}``, ``None`` where it cannot
        be formed). A margin that does not exist (no crossover: infinite) is
        ``None``.

    Raises
    ------
    ValueError
        As :func:`loop_freqresp`.
    """

def bandwidth(
    params: ParamsDict,
    controller: Literal["torque", "position"],
    arm: _Arm,
    domain: _Domain = "continuous",
    delay_samples: int = 0,
) -> float | None:
    """Closed-loop bandwidth of a controller [Hz] (SPEC §5).

    The first frequency where ``|T(jω)|`` drops below ``|T(0)|/√2`` with
    ``T = L/(1 + L)`` of the controller's inner loop: ``L_in_M`` (20) for
    ``"torque"``, ``L_in_theta`` (35) for ``"position"``. (python-control's
    ``bandwidth(T, dbdrop)`` with ``dbdrop = 20 log10(1/√2)`` is the same.)

    Parameters
    ----------
    params
        A params dict.
    controller
        ``"torque"`` or ``"position"``.
    arm, domain, delay_samples
        As in :func:`loop_freqresp`.

    Returns
    -------
    bandwidth
        [Hz], or ``None`` where ``|T|`` never drops by 3 dB (below the
        Nyquist frequency when discrete).

    Raises
    ------
    ValueError
        An unknown name or invalid ``params``.
    """

def loop_bandwidth(
    params: ParamsDict,
    loop: _Loop,
    arm: _Arm,
    domain: _Domain = "continuous",
    delay_samples: int = 0,
) -> float | None:
    """Closed-loop bandwidth [Hz] of any loop of :func:`loop_freqresp`.

    As :func:`bandwidth`, for ``T = L/(1 + L)`` of the loop named.

    Returns
    -------
    bandwidth
        [Hz] or ``None``.

    Raises
    ------
    ValueError
        As :func:`loop_freqresp`.
    """

def haptic_state_space(
    params: ParamsDict,
    controller: _Haptic,
    arm: _Arm,
    domain: _Domain = "continuous",
    delay_samples: int = 0,
) -> tuple[_F64, _F64, _F64, _F64, float | None]:
    """The full haptic closed loop of one controller as a state space.

    The plant of ``arm`` closed by the controller (reference and law,
    SPEC §4), input ``M_arm`` (hands off: the external wheel torque),
    outputs ``[M_tb, θ_mot, ω_mot, θ_s, ω_s, r]`` with ``r`` the reference
    signal (``M_tb,ref`` [Nm] for ``"open_loop"`` and ``"torque"``,
    ``θ_mot,ref`` [rad] for ``"position"``). Its eigenvalues are the roots
    of ``1 + L = 0`` of ``L_O``, ``L_o_M``, ``L_o_theta`` respectively.

    Parameters
    ----------
    params
        A params dict.
    controller
        ``"open_loop"`` (alias ``"open"``), ``"torque"`` or ``"position"``.
    arm, domain, delay_samples
        As in :func:`loop_freqresp`.

    Returns
    -------
    A, B, C, D, dt
        float64 arrays (``B``: one column, ``C``: six rows) and the sample
        time (``None`` when continuous).

    Raises
    ------
    ValueError
        An unknown name or invalid ``params``.
    """

def tracking(
    params: ParamsDict,
    controller: _Haptic,
    arm: _Arm,
    omega: npt.ArrayLike,
    domain: _Domain = "continuous",
    delay_samples: int = 0,
) -> dict[str, Any]:
    """Tracking functions of one controller (paper Fig. 6).

    Ratios of two closed-loop responses to the driver's torque ``M_arm``
    (what an H1 estimate of a driver-excited test measures): the reference
    haptic function ``M_tb/M_tb,ref`` ((10), (14)) or ``θ_mot/θ_mot,ref``
    ((26)), and ``θ_mot/M_tb`` ((11), (15), (27)) and ``ω_mot/M_tb``.

    Parameters
    ----------
    params
        A params dict.
    controller
        ``"open_loop"`` (alias ``"open"``), ``"torque"`` or ``"position"``.
    arm
        ``"none"`` or ``"rigid"``.
    omega
        Frequencies [rad/s], 1-D, finite.
    domain, delay_samples
        As in :func:`loop_freqresp`.

    Returns
    -------
    tracking
        dict of complex128 arrays ``"haptic"``, ``"theta_per_m_tb"`` [rad/Nm],
        ``"omega_per_m_tb"`` [rad/(s Nm)], and ``"stable"`` (bool, from the
        closed-loop eigenvalues).

    Raises
    ------
    ValueError
        An unknown name, a bad ``omega``, invalid ``params``.
    """

def fig4b(params: ParamsDict, j_arm: npt.ArrayLike | None = None) -> dict[str, _F64]:
    """Fig. 4b data: controller bandwidth against the arm inertia.

    Bandwidth [Hz] of ``L_in_M`` (torque) and ``L_in_theta`` (position)
    closed, continuous, arm rigid, at each ``J_arm`` (the other parameters
    from ``params``); NaN where it does not exist.

    Parameters
    ----------
    params
        A params dict.
    j_arm
        ``J_arm`` values [kg m²], 1-D; default 31 points over 0-0.15 (the
        grid of ``sbw analyze --sweep fig4b``).

    Returns
    -------
    data
        dict of float64 arrays ``"j_arm"``, ``"torque_bw_hz"``,
        ``"position_bw_hz"``.

    Raises
    ------
    ValueError
        A bad grid or an invalid parameter set (e.g. a negative ``J_arm``).
    """

def fig4c(params: ParamsDict, c_arm: npt.ArrayLike | None = None) -> dict[str, _F64]:
    """Fig. 4c data: contact-stability phase margin against the arm stiffness.

    Phase margin [deg] of ``L_d`` (24) of each controller at each ``c_arm``,
    with the arm inertia (``"rigid"``) and without (``"none"``); ``inf``
    without a gain crossover.

    Parameters
    ----------
    params
        A params dict.
    c_arm
        ``c_arm`` values [Nm/rad], 1-D; default 21 points over 0-100.

    Returns
    -------
    data
        dict of float64 arrays ``"c_arm"`` and ``"<controller>_pm_<arm>_deg"``
        for controller ``open_loop``, ``torque``, ``position`` and arm
        ``none``, ``rigid`` (the columns of ``sbw analyze --sweep fig4c``).

    Raises
    ------
    ValueError
        A bad grid or an invalid parameter set.
    """

def fig5(
    params: ParamsDict, kp: npt.ArrayLike | None = None, kd: npt.ArrayLike | None = None
) -> dict[str, _F64]:
    """Fig. 5 data: position-control bandwidth and phase margin over a gain grid.

    ``L_in_theta`` (35), continuous, with ``K_i,θ = K_d2,θ = 0`` and each
    ``(K_p,θ, K_d,θ)`` of the grid: the closed-loop bandwidth [Hz] (NaN where
    it does not exist) and the phase margin [deg] (``inf`` without a
    crossover), without (``"none"``) and with (``"rigid"``) the arm inertia.

    Parameters
    ----------
    params
        A params dict.
    kp, kd
        1-D grids [Nm/rad], [Nms/rad]; default 10 points over 10-100 and
        0.5-5.

    Returns
    -------
    data
        dict: ``"kp"``, ``"kd"`` (1-D) and ``"bw_none_hz"``,
        ``"bw_rigid_hz"``, ``"pm_none_deg"``, ``"pm_rigid_deg"`` of shape
        ``(len(kp), len(kd))``.

    Raises
    ------
    ValueError
        A bad grid (e.g. a negative gain) or an invalid parameter set.
    """

def fig6(
    params: ParamsDict, hz: npt.ArrayLike | None = None, arm: _Arm = "rigid"
) -> dict[str, Any]:
    """Fig. 6 data: tracking functions of the three controllers and the reference.

    Continuous, at each frequency: :func:`tracking` of ``"open_loop"``,
    ``"torque"`` and ``"position"``, and the reference ``G_ref`` (7)
    (``θ_mot/M_tb`` to track) and ``s G_ref`` (``ω_mot/M_tb``).

    Parameters
    ----------
    params
        A params dict.
    hz
        Frequencies [Hz], 1-D; default 121 log-spaced points over 0.1-100 Hz.
    arm
        ``"rigid"`` (default, as ``sbw analyze --sweep fig6``) or ``"none"``.

    Returns
    -------
    data
        dict: ``"hz"``; ``"g_ref"``, ``"s_g_ref"`` (complex128); and for each
        of ``"open_loop"``, ``"torque"``, ``"position"`` a dict of complex128
        arrays ``"haptic"``, ``"theta_per_m_tb"``, ``"omega_per_m_tb"``.

    Raises
    ------
    ValueError
        A bad grid or name, or an invalid parameter set.
    """

def welch(
    x: npt.ArrayLike,
    fs: float = 1.0,
    nperseg: int | None = None,
    noverlap: int | None = None,
    nfft: int | None = None,
    window: _Window = "hann",
    detrend: _Detrend = "constant",
    scaling: Literal["density", "spectrum"] = "density",
) -> tuple[_F64, _F64]:
    """Power spectral density by Welch's method, as ``scipy.signal.welch``.

    Same conventions as scipy (periodic Hann window, ``noverlap = nperseg//2``,
    constant detrending per segment, one-sided, mean over segments; density
    [units²/Hz] or spectrum [units²] scaling). Trailing samples that do not
    fill a segment are unused, as in scipy. Differences, all refusals: a
    signal shorter than ``nperseg`` (scipy shrinks ``nperseg`` with a
    warning) and non-finite samples (scipy propagates NaN) raise
    ``ValueError``.

    Parameters
    ----------
    x
        1-D signal.
    fs
        Sampling frequency [Hz].
    nperseg
        Segment length (default 256).
    noverlap
        Overlap (default ``nperseg // 2``), ``< nperseg``.
    nfft
        FFT length (default ``nperseg``), ``>= nperseg``.
    window
        ``"hann"`` or ``"boxcar"``.
    detrend
        ``"constant"``, ``"linear"`` or ``False``.
    scaling
        ``"density"`` or ``"spectrum"``.

    Returns
    -------
    f, Pxx
        float64 arrays of length ``nfft // 2 + 1``.

    Raises
    ------
    ValueError
        A bad shape, length, setting or sample; the message names the argument.
    """

def csd(
    x: npt.ArrayLike,
    y: npt.ArrayLike,
    fs: float = 1.0,
    nperseg: int | None = None,
    noverlap: int | None = None,
    nfft: int | None = None,
    window: _Window = "hann",
    detrend: _Detrend = "constant",
    scaling: Literal["density", "spectrum"] = "density",
) -> tuple[_F64, _C128]:
    """Cross spectral density by Welch's method, as ``scipy.signal.csd``.

    ``Pxy = mean over segments of conj(X) · Y`` (scaled as :func:`welch`):
    the conjugate is on the **first** argument, as in scipy, so
    ``csd(u, y) / welch(u)`` is the frequency response from ``u`` to ``y``.
    Arguments as :func:`welch`; ``x`` and ``y`` must have equal lengths
    (scipy zero-pads the shorter one).

    Returns
    -------
    f, Pxy
        float64 and complex128 arrays of length ``nfft // 2 + 1``.

    Raises
    ------
    ValueError
        As :func:`welch`, and for different lengths.
    """

def coherence(
    x: npt.ArrayLike,
    y: npt.ArrayLike,
    fs: float = 1.0,
    nperseg: int | None = None,
    noverlap: int | None = None,
    nfft: int | None = None,
    window: _Window = "hann",
    detrend: _Detrend = "constant",
) -> tuple[_F64, _F64]:
    """Magnitude-squared coherence, as ``scipy.signal.coherence``.

    ``Cxy = |Pxy|² / (Pxx Pyy)`` from :func:`welch` and :func:`csd` with the
    same settings (NaN where an auto-spectrum is zero, as in scipy).
    Arguments as :func:`csd` (there is no ``scaling``: it cancels).

    Returns
    -------
    f, Cxy
        float64 arrays of length ``nfft // 2 + 1``.

    Raises
    ------
    ValueError
        As :func:`csd`.
    """

def h1(
    u: npt.ArrayLike,
    y: npt.ArrayLike,
    fs: float,
    nperseg: int,
    noverlap: int | None = None,
    nfft: int | None = None,
    window: _Window = "hann",
    detrend: _Detrend = "constant",
) -> dict[str, Any]:
    """The H1 frequency-response estimate ``S_uy / S_uu`` and its coherence.

    Spectra as :func:`csd` / :func:`welch` (density scaling), so
    ``h == csd(u, y)[1] / welch(u)[1]`` and ``coherence`` is
    :func:`coherence` of ``(u, y)``.

    Parameters
    ----------
    u, y
        Input and output, 1-D, equal lengths, finite.
    fs, nperseg, noverlap, nfft, window, detrend
        As :func:`welch` (``nperseg`` is required).

    Returns
    -------
    frf
        dict: ``"freqs"`` [Hz], ``"h"`` (complex128), ``"coherence"``,
        ``"s_uu"``, ``"s_yy"`` (float64), ``"s_uy"`` (complex128) and
        ``"segments"`` (int, the number of averages).

    Raises
    ------
    ValueError
        As :func:`csd`.
    """

def identify(
    u: npt.ArrayLike,
    y: npt.ArrayLike,
    test: Literal["passive", "reference", "motor"],
    fs: float,
    nperseg: int,
    *,
    noverlap: int | None = None,
    nfft: int | None = None,
    window: _Window = "hann",
    detrend: _Detrend = "constant",
    c_ref: float | None = None,
    k_ref: float | None = None,
    rate: Literal["instantaneous", "backward_difference"] = "instantaneous",
    k_tb: float = 0.0,
    wheel: dict[str, float] | None = None,
    hold: Literal["sampled", "zoh"] | None = None,
    delay_samples: int = 0,
    coherence_min: float = 0.95,
    min_bins: int = 10,
    f_min: float = 0.0,
    f_max: float = ...,
    criterion: Literal["gain_phase", "linear"] = "gain_phase",
    max_iter: int = 100,
    weight_smoothing: int = 4,
) -> dict[str, Any]:
    """Identify ``J_mot`` and ``b_mot`` from one of the paper's three tests.

    The H1 estimate of ``(u, y)`` (:func:`h1`) and the weighted least-squares
    fit of the test's model on log gain and phase (SPEC §6, paper §II.C-D),
    using only bins with coherence ``>= coherence_min`` in
    ``[f_min, f_max]``; each bin weighted by ``γ̄²/(1 − γ̄²)`` with the
    coherence averaged over ``2 weight_smoothing + 1`` neighbouring bins.
    Standard errors from the residuals (corrected for the window's bin-to-bin
    correlation), 95 % intervals with Student-t quantiles.

    Parameters
    ----------
    u, y
        Input and output of the test, 1-D, equal lengths, sampled at ``fs``:
        - ``"passive"`` (a): ``M_mot = 0``, driver excitation; ``u = M_tb``,
          ``y = θ_mot``; model ``1/(J s² + b s)`` (5).
        - ``"reference"`` (b): ``M_mot = c_ref θ_mot + k_ref ω_mot``, driver
          excitation; ``u = M_mot`` (the command), ``y = M_tb``; model (6)
          with the sampled-data corrections (``rate``, ``k_tb``).
        - ``"motor"`` (c): hands off, motor excitation; ``u = M_mot``,
          ``y = θ_mot``; model ``−1/(J s² + b s)``, which identifies
          ``J_mot + J_s`` and ``b_mot + b_s`` below the torsion mode, or with
          ``wheel`` given ``−1/(J s² + b s + Q(s))``, which identifies
          ``J_mot``, ``b_mot``.
    test
        ``"passive"``, ``"reference"`` or ``"motor"``.
    fs, nperseg
        Sampling frequency [Hz] and Welch segment length.
    noverlap, nfft, window, detrend
        As :func:`welch`.
    c_ref, k_ref
        The reference law of ``"reference"`` [Nm/rad], [Nms/rad] (required
        there, only used there).
    rate
        ``"instantaneous"`` (the drive's ``ω_mot``) or
        ``"backward_difference"``: how the law of ``"reference"`` got ``ω_mot``.
    k_tb
        ``"reference"``: torsion-bar damping of the sampled torque sensor
        [Nms/rad] (0 neglects its term).
    wheel
        ``"motor"``: ``{"j_s", "b_s", "c_tb", "k_tb"}`` of the wheel side.
    hold
        ``"sampled"`` (the input is a sampled continuous signal) or ``"zoh"``
        (a command held for one period); default ``"sampled"`` for
        ``"passive"``, ``"zoh"`` otherwise.
    delay_samples
        Transport delay of a held input [periods].
    coherence_min, min_bins, f_min, f_max
        The coherence gate (default 0.95), the fewest bins it must pass
        (default 10), the band [Hz].
    criterion
        ``"gain_phase"`` (Gauss-Newton on log gain and phase) or ``"linear"``.
    max_iter, weight_smoothing
        Gauss-Newton iterations; half-width of the coherence smoothing.

    Returns
    -------
    fit
        dict: ``"j_mot"``, ``"b_mot"``, ``"j_mot_ci"``, ``"b_mot_ci"``
        (95 % intervals ``[lo, hi]``), ``"j_mot_se"``, ``"b_mot_se"``,
        ``"bins_used"``, ``"covariance"`` (2×2), ``"dof"``,
        ``"rms_log_gain"``, ``"rms_phase"``, ``"iterations"``; and the H1
        estimate (the keys of :func:`h1`) with ``"model"`` (the fitted
        model at every bin, complex128, NaN at 0 Hz), ``"used"`` (bool mask
        of the bins fitted) and ``"weight"`` (their weights, 0 elsewhere).

    Raises
    ------
    ValueError
        A bad signal or option (named), too few bins passing the gate ("too
        weak to identify"), or a fit that fails or is not physical.
    TypeError
        A wrongly typed argument.
    """

def targets(params: ParamsDict) -> list[dict[str, Any]]:
    """The reproduction targets R1-R8 and R10 of SPEC §7 judged on a parameter set.

    The rows of ``sbw analyze``'s reproduction table (the paper's claim,
    the criterion and its tolerance, what ``params`` gives, the status),
    R1-R8 judged on the continuous design as the paper's analysis is, R10
    on the sampled loop with 0 and 1 sample of command delay.

    Returns
    -------
    targets
        list of dicts ``{"id", "paper", "criterion", "tolerance",
        "reproduced", "status", "met", "passed", "checks", "why_not"}``:
        ``status`` is ``"met"``, ``"partly met"`` or ``"not met"``,
        ``passed`` of ``checks`` parts hold, ``why_not`` lists the others
        with their residuals.

    Raises
    ------
    ValueError
        Invalid ``params``.
    """
