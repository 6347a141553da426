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
params_from_toml
    A TOML parameter file (``sbw --params FILE``) as a params dict.
loop_freqresp, loop_state_space, margins, bandwidth, loop_bandwidth
    The loops of SPEC §5 (``L_O``, ``L_in_M``, ``L_o_M``, ``L_in_theta``,
    ``L_o_theta``, ``L_d_<controller>``): frequency response, state space,
    phase / gain / delay margins, closed-loop bandwidth; checked against
    python-control's ``stability_margins`` and ``bandwidth``.
haptic_state_space, tracking
    The full haptic closed loop of a controller and its tracking functions.
fig4b, fig4c, fig5, fig6, targets
    The data of the paper's figures (as ``sbw analyze --sweep``) and the
    reproduction targets R1-R8.
welch, csd, coherence, h1, identify
    System identification (SPEC §6): Welch spectra equal to scipy's, the H1
    estimate with coherence, the weighted gain/phase fit of ``J_mot``,
    ``b_mot`` for the paper's three tests.

robust_tune
    Gains whose phase margin and bandwidth hold for a stated fraction of a
    population (issue 19; needs scipy and pandas), see :mod:`sbw.robust`.

Monte-Carlo sweeps over a population of parameters (issue 19) are in
:mod:`sbw.sweep` (``import sbw.sweep``; needs scipy, pandas, pyarrow, and
dask.distributed for a cluster): ``python -m sbw.sweep SPEC.toml --samples N
--out DIR``.

``python -m sbw.report --out DIR`` draws the figures (needs matplotlib).
"""

from ._sbw import (
    __version__,
    bandwidth,
    coherence,
    csd,
    discretize,
    fig4b,
    fig4c,
    fig5,
    fig6,
    h1,
    haptic_state_space,
    identify,
    loop_bandwidth,
    loop_freqresp,
    loop_state_space,
    margins,
    params_from_toml,
    plant_state_space,
    preset,
    presets,
    simulate,
    sos_filter,
    sos_reference,
    sosfilt,
    targets,
    tracking,
    validate,
    version,
    welch,
)
from .robust import robust_tune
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
    "bandwidth",
    "coherence",
    "csd",
    "discretize",
    "fig4b",
    "fig4c",
    "fig5",
    "fig6",
    "h1",
    "haptic_state_space",
    "identify",
    "loop_bandwidth",
    "loop_freqresp",
    "loop_state_space",
    "margins",
    "params_from_toml",
    "plant_state_space",
    "preset",
    "presets",
    "robust_tune",
    "simulate",
    "sos_filter",
    "sos_reference",
    "sosfilt",
    "targets",
    "tracking",
    "validate",
    "version",
    "welch",
]
