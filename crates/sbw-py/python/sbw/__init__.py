"""sbw: haptic feedback control for steer-by-wire (Chugh et al., ITSC 2018).

Python bindings of the Rust implementation, for analysing and verifying
designs next to scipy and python-control. Everything is SI (rad, rad/s, Nm,
kg m², s); equation numbers are the paper's.

Parameters are plain dicts (:class:`ParamsDict`), e.g. ``sbw.preset("start")``;
every function that takes ``params`` parses them strictly (unknown or missing
keys raise ``ValueError`` naming the key, wrong types ``TypeError``) and
validates them (``ValueError`` naming the field).

Functions
---------
version, presets, preset, validate
    Package version, built-in parameter sets, validation.
plant_state_space
    Continuous ``(A, B, C, D)`` of the plant (1)-(4).
discretize
    Exact ZOH or (pre-warped) Tustin of any ``(A, B, C, D)``; agrees with
    ``scipy.signal.cont2discrete``.
sos_reference, sos_filter
    The reference cascades ``G_ref``, ``G_ref^-1 F`` and the filters
    ``F``, ``F s``, ``F s^2`` in scipy's ``sos`` layout.
sosfilt
    Filter a signal through an ``sos`` cascade in one of sbw's realisations
    (DF2T, DF1, state-variable), in float64 or float32.
simulate
    One closed-loop run (plant, sensors, haptic controller or identification
    law, virtual driver) as a dict of time series named like the MCAP log;
    its linear case equals ``scipy.signal.dlsim`` of the same discrete
    interconnection.
"""

from ._sbw import (
    __version__,
    discretize,
    plant_state_space,
    preset,
    presets,
    simulate,
    sos_filter,
    sos_reference,
    sosfilt,
    validate,
    version,
)
from ._types import (
    ChirpExcitationDict,
    ExcitationDict,
    GainsDict,
    MultisineExcitationDict,
    NoiseExcitationDict,
    ParamsDict,
    PositionGainsDict,
    ReferenceDict,
    SineExcitationDict,
    StepExcitationDict,
    TorqueGainsDict,
)

__all__ = [
    "ChirpExcitationDict",
    "ExcitationDict",
    "GainsDict",
    "MultisineExcitationDict",
    "NoiseExcitationDict",
    "ParamsDict",
    "PositionGainsDict",
    "ReferenceDict",
    "SineExcitationDict",
    "StepExcitationDict",
    "TorqueGainsDict",
    "__version__",
    "discretize",
    "plant_state_space",
    "preset",
    "presets",
    "simulate",
    "sos_filter",
    "sos_reference",
    "sosfilt",
    "validate",
    "version",
]
