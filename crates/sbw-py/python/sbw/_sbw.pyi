"""Native core of the ``sbw`` package (import ``sbw``, not this module).

Type stubs, written by hand and checked against the extension with
``python -m mypy.stubtest sbw``.
"""

from typing import Literal, overload

import numpy as np
import numpy.typing as npt

from sbw._types import ParamsDict

_F64 = npt.NDArray[np.float64]
_F32 = npt.NDArray[np.float32]
_Config = Literal["hands_off", "rigid", "impedance"]
_Method = Literal["zoh", "tustin"]
_Reference = Literal["g_ref", "g_ref_inv_f"]
_Filter = Literal["lowpass", "lowpass_derivative", "lowpass_second_derivative"]
_Realisation = Literal["df2t", "df1", "svf"]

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
