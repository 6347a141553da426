"""Typed shapes of the params dict (see :func:`sbw.preset`).

All values are SI: kg m², Nms/rad, Nm/rad, rad/s, s. Every key is required
and unknown keys are rejected by every function that takes ``params``.
"""

from __future__ import annotations

import typing

__all__ = [
    "GainsDict",
    "ParamsDict",
    "PositionGainsDict",
    "ReferenceDict",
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


class TorqueGainsDict(typing.TypedDict):
    """``G_Fb,M = kp + ki/s`` (13)."""

    kp: float
    ki: float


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
