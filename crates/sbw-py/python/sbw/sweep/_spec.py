"""The uncertainty spec of a sweep: parsing, validation and sampling.

A spec is a dict (or a TOML file of the same shape)::

    base = "rig"            # a preset name (sbw.presets()) or, from Python, a params dict
    sampler = "sobol"       # "sobol" | "lhs" | "mc"
    seed = 1                # the sweep seed, 0 <= seed < 2**63
    samples = 1024          # optional; the CLI's --samples overrides it

    [params.c_tb]           # one table per uncertain parameter
    dist = "uniform"        # "fixed" | "uniform" | "loguniform" | "normal"
    low = 500.0
    high = 1500.0

    [params.b_mot]
    dist = "normal"
    mean = 0.18
    std = 0.04              # truncated to [low, high], default the SPEC §7 range

    [metrics]               # optional, defaults below
    domains = ["c", "d0", "d1"]
    controllers = ["open_loop", "torque", "position"]
    bandwidth = true
    contact = true
    c_arm_grid = []         # extra: contact stability at these c_arm [Nm/rad]

    [simulate]              # optional: one closed-loop run per sample and controller
    controllers = ["torque"]
    ...

Every parameter is kept inside SPEC §7's physical range: a bound, mean or
fixed value outside it is an error naming the field, never clamped. The
parameters not named keep the base set's value.
"""

from __future__ import annotations

import math
import sys
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

from .. import _sbw

__all__ = [
    "RANGES",
    "ParamDist",
    "Spec",
    "SpecError",
    "parse_spec",
    "load_spec",
]


class SpecError(ValueError):
    """A bad sweep spec; the message starts with the field, e.g. ``params.c_tb.high``."""


#: SPEC §7 physical ranges (inclusive), in the order of the sample columns.
RANGES: dict[str, tuple[float, float]] = {
    "j_s": (0.02, 0.06),
    "b_s": (0.005, 0.5),
    "c_tb": (50.0, 2000.0),
    "k_tb": (0.01, 1.0),
    "j_mot": (0.002, 0.03),
    "b_mot": (0.01, 0.5),
    "j_arm": (0.0, 0.15),
    "c_arm": (0.0, 100.0),
    "k_arm": (0.5, 5.0),
}

DOMAINS: dict[str, tuple[str, int]] = {
    "c": ("continuous", 0),
    "d0": ("discrete", 0),
    "d1": ("discrete", 1),
}
CONTROLLER_LOOPS: dict[str, tuple[str, ...]] = {
    "open_loop": ("L_O",),
    "torque": ("L_in_M", "L_o_M"),
    "position": ("L_in_theta", "L_o_theta"),
}
SAMPLERS = ("sobol", "lhs", "mc")
DISTS = ("fixed", "uniform", "loguniform", "normal")
_DIST_KEYS = {
    "fixed": {"dist", "value"},
    "uniform": {"dist", "low", "high"},
    "loguniform": {"dist", "low", "high"},
    "normal": {"dist", "mean", "std", "low", "high"},
}
_TOP_KEYS = {"base", "sampler", "seed", "samples", "params", "metrics", "simulate", "summary"}
_METRIC_KEYS = {"domains", "controllers", "bandwidth", "contact", "c_arm_grid"}
_SIM_KEYS = {
    "controllers",
    "config",
    "excitation",
    "duration",
    "delay_samples",
    "sensors",
    "quantum",
    "oversampling",
    "hf_hz",
}
_SUMMARY_KEYS = {"map", "pm_deg"}


def _num(path: str, v: Any) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise SpecError(f"{path}: must be a number, got {type(v).__name__} {v!r}")
    x = float(v)
    if not math.isfinite(x):
        raise SpecError(f"{path}: must be finite, got {x!r}")
    return x


def _int(path: str, v: Any, lo: int, hi: int) -> int:
    if isinstance(v, bool) or not isinstance(v, int):
        raise SpecError(f"{path}: must be an integer, got {type(v).__name__} {v!r}")
    if not lo <= v <= hi:
        raise SpecError(f"{path}: must be in [{lo}, {hi}], got {v}")
    return v


def _in_range(path: str, name: str, x: float) -> None:
    lo, hi = RANGES[name]
    if not lo <= x <= hi:
        raise SpecError(f"{path} = {x:g} is outside the SPEC §7 range [{lo:g}, {hi:g}] of {name}")


def _keys(path: str, d: Mapping[str, Any], allowed: set[str]) -> None:
    for k in d:
        if k not in allowed:
            raise SpecError(f"{path}.{k}: unknown key (allowed: {', '.join(sorted(allowed))})")


@dataclass(frozen=True)
class ParamDist:
    """One parameter's distribution, already checked against SPEC §7."""

    name: str
    dist: str
    value: float = 0.0
    low: float = 0.0
    high: float = 0.0
    mean: float = 0.0
    std: float = 0.0

    @property
    def fixed(self) -> bool:
        return self.dist == "fixed"

    def ppf(self, u: np.ndarray) -> np.ndarray:
        """Map unit-interval points to this parameter (inverse CDF)."""
        if self.dist == "fixed":
            return np.full(u.shape, self.value)
        if self.dist == "uniform":
            return self.low + u * (self.high - self.low)
        if self.dist == "loguniform":
            a, b = math.log(self.low), math.log(self.high)
            return np.exp(a + u * (b - a))
        from scipy.stats import truncnorm  # type: ignore[import-untyped,unused-ignore]

        a = (self.low - self.mean) / self.std
        b = (self.high - self.mean) / self.std
        x = truncnorm.ppf(u, a, b, loc=self.mean, scale=self.std)
        return np.clip(x, self.low, self.high)  # only ulp-level rounding at the ends

    def to_dict(self) -> dict[str, Any]:
        if self.dist == "fixed":
            return {"dist": "fixed", "value": self.value}
        if self.dist == "normal":
            return {"dist": "normal", "mean": self.mean, "std": self.std, "low": self.low, "high": self.high}
        return {"dist": self.dist, "low": self.low, "high": self.high}


def _parse_param(name: str, raw: Any) -> ParamDist:
    path = f"params.{name}"
    if name not in RANGES:
        raise SpecError(f"{path}: unknown parameter (known: {', '.join(RANGES)})")
    if not isinstance(raw, Mapping):
        v = _num(path, raw)
        _in_range(path, name, v)
        return ParamDist(name, "fixed", value=v)
    dist = raw.get("dist")
    if dist not in DISTS:
        raise SpecError(f"{path}.dist: must be one of {', '.join(DISTS)}, got {dist!r}")
    _keys(path, raw, _DIST_KEYS[dist])
    if dist == "fixed":
        if "value" not in raw:
            raise SpecError(f"{path}.value: required for dist = 'fixed'")
        v = _num(f"{path}.value", raw["value"])
        _in_range(f"{path}.value", name, v)
        return ParamDist(name, "fixed", value=v)
    if dist in ("uniform", "loguniform"):
        for k in ("low", "high"):
            if k not in raw:
                raise SpecError(f"{path}.{k}: required for dist = {dist!r}")
        lo = _num(f"{path}.low", raw["low"])
        hi = _num(f"{path}.high", raw["high"])
        _in_range(f"{path}.low", name, lo)
        _in_range(f"{path}.high", name, hi)
        if hi < lo:
            raise SpecError(f"{path}.high: negative width (high = {hi:g} < low = {lo:g})")
        if dist == "loguniform" and lo <= 0.0:
            raise SpecError(f"{path}.low: must be > 0 for dist = 'loguniform', got {lo:g}")
        return ParamDist(name, dist, low=lo, high=hi)
    for k in ("mean", "std"):
        if k not in raw:
            raise SpecError(f"{path}.{k}: required for dist = 'normal'")
    mean = _num(f"{path}.mean", raw["mean"])
    std = _num(f"{path}.std", raw["std"])
    if std <= 0.0:
        raise SpecError(f"{path}.std: negative width (std must be > 0, got {std:g})")
    lo = _num(f"{path}.low", raw.get("low", RANGES[name][0]))
    hi = _num(f"{path}.high", raw.get("high", RANGES[name][1]))
    _in_range(f"{path}.low", name, lo)
    _in_range(f"{path}.high", name, hi)
    _in_range(f"{path}.mean", name, mean)
    if not hi > lo:
        raise SpecError(f"{path}.high: negative width (high = {hi:g} <= low = {lo:g})")
    return ParamDist(name, "normal", mean=mean, std=std, low=lo, high=hi)


@dataclass(frozen=True)
class Metrics:
    domains: tuple[str, ...] = ("c", "d0", "d1")
    controllers: tuple[str, ...] = ("open_loop", "torque", "position")
    bandwidth: bool = True
    contact: bool = True
    c_arm_grid: tuple[float, ...] = ()


@dataclass(frozen=True)
class Simulate:
    controllers: tuple[str, ...] = ("torque",)
    config: str = "impedance"
    excitation: Any = "multisine"
    duration: float = 2.0
    delay_samples: int = 1
    sensors: str = "rig"
    quantum: float | None = None
    oversampling: int = 10
    hf_hz: float = 40.0


@dataclass(frozen=True)
class Spec:
    """A checked sweep spec (see the module docstring)."""

    base: dict[str, Any]
    base_name: str
    sampler: str
    seed: int
    samples: int | None
    params: tuple[ParamDist, ...]
    metrics: Metrics = field(default_factory=Metrics)
    simulate: Simulate | None = None
    summary_map: tuple[str, str] | None = None
    summary_pm_deg: float = 30.0

    @property
    def sampled(self) -> tuple[ParamDist, ...]:
        return tuple(p for p in self.params if not p.fixed)

    def with_seed(self, seed: int) -> "Spec":
        import dataclasses

        _int("seed", seed, 0, 2**63 - 1)
        return dataclasses.replace(self, seed=seed)

    def with_base(self, base: Mapping[str, Any], name: str = "custom") -> "Spec":
        import dataclasses

        b = dict(base)
        _sbw.validate(b)  # type: ignore[arg-type]
        return dataclasses.replace(self, base=b, base_name=name)


def parse_spec(raw: Mapping[str, Any] | Spec) -> Spec:
    """Check a spec dict; raises :class:`SpecError` (a ``ValueError``) naming the field."""
    if isinstance(raw, Spec):
        return raw
    if not isinstance(raw, Mapping):
        raise SpecError(f"spec: must be a dict or a TOML path, got {type(raw).__name__}")
    _keys("spec", raw, _TOP_KEYS)
    base_raw = raw.get("base", "rig")
    if isinstance(base_raw, str):
        if base_raw not in _sbw.presets():
            raise SpecError(f"base: unknown preset {base_raw!r} (known: {', '.join(_sbw.presets())})")
        base: dict[str, Any] = dict(_sbw.preset(base_raw))
        base_name = base_raw
    elif isinstance(base_raw, Mapping):
        base = dict(base_raw)
        try:
            _sbw.validate(base)  # type: ignore[arg-type]
        except (ValueError, TypeError) as e:
            raise SpecError(f"base: {e}") from e
        base_name = "custom"
    else:
        raise SpecError(f"base: must be a preset name or a params dict, got {type(base_raw).__name__}")
    sampler = raw.get("sampler", "sobol")
    if sampler not in SAMPLERS:
        raise SpecError(f"sampler: must be one of {', '.join(SAMPLERS)}, got {sampler!r}")
    seed = _int("seed", raw.get("seed", 0), 0, 2**63 - 1)
    samples = raw.get("samples")
    if samples is not None:
        samples = _int("samples", samples, 1, 10**9)
    praw = raw.get("params", {})
    if not isinstance(praw, Mapping):
        raise SpecError("params: must be a table of parameter distributions")
    given = {name: _parse_param(name, v) for name, v in praw.items()}
    params = []
    for name in RANGES:
        if name in given:
            params.append(given[name])
        else:
            params.append(ParamDist(name, "fixed", value=float(base[name])))
    metrics = _parse_metrics(raw.get("metrics", {}))
    sim = raw.get("simulate")
    simulate = None if sim is None or sim is False else _parse_simulate(sim)
    if (not metrics.controllers or (not metrics.domains and not metrics.contact)) and simulate is None:
        raise SpecError("metrics: nothing to evaluate (no domain or controller, no contact loop, no [simulate])")
    smap: tuple[str, str] | None = None
    pm_deg = 30.0
    sraw = raw.get("summary", {})
    if not isinstance(sraw, Mapping):
        raise SpecError("summary: must be a table")
    _keys("summary", sraw, _SUMMARY_KEYS)
    if "map" in sraw:
        m = sraw["map"]
        if not (isinstance(m, (list, tuple)) and len(m) == 2 and all(x in RANGES for x in m) and m[0] != m[1]):
            raise SpecError(f"summary.map: must be two different parameter names of {', '.join(RANGES)}, got {m!r}")
        smap = (m[0], m[1])
    if "pm_deg" in sraw:
        pm_deg = _num("summary.pm_deg", sraw["pm_deg"])
    spec = Spec(base, base_name, sampler, seed, samples, tuple(params), metrics, simulate, smap, pm_deg)
    # The base set with every sampled parameter at a range end must still be
    # a valid params dict (other fields, e.g. the reference, are not swept).
    for end in (0.0, 1.0):
        q = point_params(spec, {p.name: float(p.ppf(np.array([end]))[0]) for p in spec.sampled})
        try:
            _sbw.validate(q)  # type: ignore[arg-type]
        except ValueError as e:
            raise SpecError(f"params: the base set at the {'low' if end == 0 else 'high'} ends is invalid: {e}") from e
    return spec


def _parse_metrics(m: Any) -> Metrics:
    if not isinstance(m, Mapping):
        raise SpecError("metrics: must be a table")
    _keys("metrics", m, _METRIC_KEYS)
    d = Metrics()
    doms = tuple(m.get("domains", d.domains))
    for x in doms:
        if x not in DOMAINS:
            raise SpecError(f"metrics.domains: {x!r} is not one of {', '.join(DOMAINS)}")
    ctrls = tuple(m.get("controllers", d.controllers))
    for x in ctrls:
        if x not in CONTROLLER_LOOPS:
            raise SpecError(f"metrics.controllers: {x!r} is not one of {', '.join(CONTROLLER_LOOPS)}")
    grid = tuple(_num("metrics.c_arm_grid", x) for x in m.get("c_arm_grid", ()))
    for x in grid:
        _in_range("metrics.c_arm_grid", "c_arm", x)
    for k in ("bandwidth", "contact"):
        if k in m and not isinstance(m[k], bool):
            raise SpecError(f"metrics.{k}: must be true or false, got {m[k]!r}")
    return Metrics(doms, ctrls, bool(m.get("bandwidth", True)), bool(m.get("contact", True)), grid)


def _parse_simulate(s: Any) -> Simulate:
    if s is True:
        return Simulate()
    if not isinstance(s, Mapping):
        raise SpecError("simulate: must be a table or true")
    _keys("simulate", s, _SIM_KEYS)
    d = Simulate()
    ctrls = tuple(s.get("controllers", d.controllers))
    for x in ctrls:
        if x not in CONTROLLER_LOOPS:
            raise SpecError(f"simulate.controllers: {x!r} is not one of {', '.join(CONTROLLER_LOOPS)}")
    dur = _num("simulate.duration", s.get("duration", d.duration))
    if not 0.001 <= dur <= 3600:
        raise SpecError(f"simulate.duration: must be in [0.001, 3600] s, got {dur:g}")
    hf = _num("simulate.hf_hz", s.get("hf_hz", d.hf_hz))
    q = s.get("quantum", d.quantum)
    return Simulate(
        controllers=ctrls,
        config=str(s.get("config", d.config)),
        excitation=s.get("excitation", d.excitation),
        duration=dur,
        delay_samples=_int("simulate.delay_samples", s.get("delay_samples", d.delay_samples), 0, 1),
        sensors=str(s.get("sensors", d.sensors)),
        quantum=None if q is None else _num("simulate.quantum", q),
        oversampling=_int("simulate.oversampling", s.get("oversampling", d.oversampling), 1, 1000),
        hf_hz=hf,
    )


def load_spec(path: str | Path) -> Spec:
    """Read a TOML spec (see the module docstring)."""
    with open(path, "rb") as f:
        try:
            raw = tomllib.load(f)
        except tomllib.TOMLDecodeError as e:
            raise SpecError(f"spec: {path}: {e}") from e
    return parse_spec(raw)


def point_params(spec: Spec, values: Mapping[str, float]) -> dict[str, Any]:
    """The base params dict with ``values`` (and the spec's fixed values) set."""
    q = dict(spec.base)
    for p in spec.params:
        q[p.name] = float(values[p.name]) if p.name in values else p.value
    return q


def sample_seed(seed: int, index: int) -> int:
    """The seed of sample ``index`` (its MC point, its simulation noise):
    ``SeedSequence(seed, spawn_key=(index,))``, independent of chunking."""
    ss = np.random.SeedSequence(seed, spawn_key=(index,))
    return int(ss.generate_state(1, np.uint64)[0])


def unit_points(spec: Spec, n: int) -> np.ndarray:
    """``(n, d)`` points in ``[0, 1)^d`` for the ``d`` sampled parameters."""
    d = len(spec.sampled)
    if n < 1:
        raise SpecError(f"samples: must be >= 1, got {n}")
    if d == 0:
        return np.zeros((n, 0))
    if spec.sampler == "mc":
        u = np.empty((n, d))
        for i in range(n):
            u[i] = np.random.default_rng(np.random.SeedSequence(spec.seed, spawn_key=(i,))).random(d)
        return u
    from scipy.stats import qmc  # type: ignore[import-untyped,unused-ignore]

    if spec.sampler == "sobol":
        eng: Any = qmc.Sobol(d, scramble=True, seed=spec.seed)
        with warnings.catch_warnings():
            # Sobol's balance holds for powers of two; other n are still
            # the sequence's first n points (documented, not an error).
            warnings.filterwarnings("ignore", message=".*balance properties.*")
            return np.asarray(eng.random(n))
    eng = qmc.LatinHypercube(d, seed=spec.seed)
    return np.asarray(eng.random(n))


def sample_values(spec: Spec, n: int) -> np.ndarray:
    """``(n, 9)`` parameter values, columns in :data:`RANGES` order."""
    u = unit_points(spec, n)
    out = np.empty((n, len(spec.params)))
    j = 0
    for k, p in enumerate(spec.params):
        if p.fixed:
            out[:, k] = p.value
        else:
            out[:, k] = p.ppf(u[:, j])
            j += 1
    return out
