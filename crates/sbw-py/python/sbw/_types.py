"""Typed shapes of the params dict (see :func:`sbw.preset`) and of the
excitation dicts of :func:`sbw.simulate`.

All values are SI: kg m², Nms/rad, Nm/rad, rad/s, s. Every params key is
required and unknown keys are rejected by every function that takes
``params``. In an excitation dict only ``kind`` is required; a missing field
takes the CLI's default, an unknown key is rejected.
"""

from __future__ import annotations

import typing

__all__ = [
    "ChirpExcitationDict",
    "ExcitationDict",
    "FeedbackFilterDict",
    "GainsDict",
    "MultisineExcitationDict",
    "NoiseExcitationDict",
    "ParamsDict",
    "PositionGainsDict",
    "ReferenceDict",
    "SineExcitationDict",
    "StepExcitationDict",
    "TorqueGainsDict",
]


class ReferenceDict(typing.TypedDict):
    """The steering-feel reference ``G_ref`` (7) and the filter ``F`` of (8)."""

    num: typing.List[float]
    """``[b2, b1, b0]`` of ``G_ref``, highest power first; ``b2 > 0``."""
    den: typing.List[float]
    """``[a4, a3, a2, a1, a0]`` of ``G_ref``, highest power first; Hurwitz."""
    omega_f: float
    """Natural frequency of F [rad/s] (default 200, T_f = 5 ms)."""
    d_f: float
    """Damping ratio of F (default 1)."""


class FeedbackFilterDict(typing.TypedDict, total=False):
    """The optional filter ``H`` on the measured ``M_tb`` of torque control
    (beyond the paper): ``{"kind": "lowpass", "omega", "zeta"}`` for
    ``ω²/(s² + 2ζω s + ω²)`` or ``{"kind": "notch", "omega", "zeta_z",
    "zeta_p"}`` for ``(s² + 2ζ_z ω s + ω²)/(s² + 2ζ_p ω s + ω²)``; ``omega``
    in rad/s below π/T_s."""

    kind: typing.Literal["lowpass", "notch"]
    omega: float
    zeta: float
    zeta_z: float
    zeta_p: float


class _TorqueGainsRequired(typing.TypedDict):
    kp: float
    ki: float


class TorqueGainsDict(_TorqueGainsRequired, total=False):
    """``G_Fb,M = kp + ki/s`` (13) on ``M_tb,ref − H M_tb``; ``filter``
    (``H``) is optional, absent is the paper's ``H = 1``."""

    filter: FeedbackFilterDict


class PositionGainsDict(typing.TypedDict):
    """``M_mot = (kp + ki/s + F(s)(kd s + kd2 s²)) (θ_mot − θ_mot,ref)`` (29)."""

    kp: float
    kd: float
    ki: float
    kd2: float


class GainsDict(typing.TypedDict):
    """Gains of both closed-loop controllers."""

    torque: TorqueGainsDict
    position: PositionGainsDict


class ParamsDict(typing.TypedDict):
    """A complete parameter set: plant (1)-(3), arm (4), reference, gains, T_s."""

    j_s: float
    """Steering-wheel inertia J_s [kg m²], > 0."""
    b_s: float
    """Steering viscous damping b_s [Nms/rad], >= 0."""
    c_tb: float
    """Torsion-bar stiffness c_tb [Nm/rad], > 0."""
    k_tb: float
    """Torsion-bar damping k_tb [Nms/rad], >= 0."""
    j_mot: float
    """Feedback-motor inertia J_mot [kg m²], > 0."""
    b_mot: float
    """Feedback-motor viscous damping b_mot [Nms/rad], >= 0."""
    j_arm: float
    """Arm inertia J_arm [kg m²], >= 0 (rigidly on the wheel when hands-on)."""
    c_arm: float
    """Arm muscle stiffness c_arm [Nm/rad], >= 0."""
    k_arm: float
    """Arm muscle damping k_arm [Nms/rad], >= 0."""
    reference: ReferenceDict
    gains: GainsDict
    ts: float
    """Controller period T_s [s], > 0 (default 1 ms)."""


class _StepKind(typing.TypedDict):
    kind: typing.Literal["step"]


class StepExcitationDict(_StepKind, total=False):
    """A step of ``amplitude`` (default: see :func:`sbw.simulate`) at ``t0`` [s] (0.5)."""

    amplitude: float
    t0: float


class _SineKind(typing.TypedDict):
    kind: typing.Literal["sine"]


class SineExcitationDict(_SineKind, total=False):
    """``amplitude · sin(2π hz t)``, ``hz`` [Hz] (default 2)."""

    amplitude: float
    hz: float


class _ChirpKind(typing.TypedDict):
    kind: typing.Literal["chirp"]


class ChirpExcitationDict(_ChirpKind, total=False):
    """A logarithmic chirp ``f0 → f1`` [Hz] (0.2, 10) over ``duration`` [s]
    (default: the run's), then holding ``f1``."""

    amplitude: float
    f0: float
    f1: float
    duration: float


class _MultisineKind(typing.TypedDict):
    kind: typing.Literal["multisine"]


class MultisineExcitationDict(_MultisineKind, total=False):
    """``tones`` (40, at most 64) log-spaced sines in ``[f0, f1]`` [Hz]
    (0.2, 10) with seeded phases, scaled to the RMS value ``rms``."""

    rms: float
    f0: float
    f1: float
    tones: int


class _NoiseKind(typing.TypedDict):
    kind: typing.Literal["noise"]


class NoiseExcitationDict(_NoiseKind, total=False):
    """Seeded Gaussian noise through ``w²/(s + w)²`` at ``cutoff_hz`` [Hz]
    (10), stationary RMS ``rms``."""

    rms: float
    cutoff_hz: float


ExcitationDict = typing.Union[
    StepExcitationDict,
    SineExcitationDict,
    ChirpExcitationDict,
    MultisineExcitationDict,
    NoiseExcitationDict,
]
"""Any excitation dict of :func:`sbw.simulate`."""
