"""Native core of the ``sbw`` package (import ``sbw``, not this module).

Type stubs, written by hand and checked against the extension with
``python -m mypy.stubtest sbw``.
"""

from typing import Literal, overload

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

    Returns
    -------
    trace
        dict of float64 1-D arrays, one value per period: ``"t"``, the period
        start times [s], and the logged signals as ``"topic.field"``, the
        MCAP log's channels (see Notes).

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
