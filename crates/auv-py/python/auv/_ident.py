"""Identification and diagnosis from measured data (DataFrame, dict of arrays or CSV path)."""

from __future__ import annotations

import json
import os
import warnings
from dataclasses import dataclass, field
from typing import Any, Dict, List, Mapping, Optional, Sequence, Union

import numpy as np

from auv import _auv
from auv._frames import columns_of

DataLike = Union[str, "os.PathLike[str]", Mapping[str, Any], Any]


class AtBoundWarning(UserWarning):
    """A fitted parameter ended at one of its bounds (``Identification.at_bound``)."""


def _experiment(data: DataLike, name: str, rename: Mapping[str, str], units: Mapping[str, str]):
    """One native experiment from a CSV path (parsed in Rust, as ``auv ident`` does), a
    DataFrame or a dict of arrays (column ``t`` in seconds)."""
    if isinstance(data, _auv.Experiment):
        return data
    if isinstance(data, (str, os.PathLike)):
        path = os.fspath(data)
        try:
            with open(path, encoding="utf-8") as f:
                text = f.read()
        except OSError as e:
            raise _auv.DataError(f"cannot read {path}: {e.strerror}") from None
        return _auv.Experiment.from_csv(text, path, list(rename.items()), list(units.items()))
    t, cols = columns_of(data, where=name)
    renamed = [(rename.get(k, k), v) for k, v in cols.items()]
    if "t" in rename.values():
        raise ValueError("rename `t` before passing the data")
    return _auv.Experiment.from_columns(name, t, renamed, list(units.items()))


def _experiments(data, prefix: str, rename, units) -> List[Any]:
    """A list of native experiments: one data set, or a list of them (several experiments)."""
    if isinstance(data, (list, tuple)):
        return [_experiment(d, f"{prefix}{i + 1}", rename, units) for i, d in enumerate(data)]
    return [_experiment(data, prefix, rename, units)]


@dataclass
class Trace:
    """Measured and simulated outputs of one validation experiment (free run from its first
    sample)."""

    name: str
    t: np.ndarray
    outputs: List[str]
    measured: np.ndarray
    simulated: Dict[str, np.ndarray]

    def frame(self):
        """The trace as a DataFrame: ``t``, then ``<channel>`` (measured) and
        ``<channel>_<model>`` (simulated) per output."""
        import pandas as pd

        cols: Dict[str, np.ndarray] = {"t": self.t}
        for j, c in enumerate(self.outputs):
            cols[c] = self.measured[:, j]
            for label, sim in self.simulated.items():
                cols[f"{c}_{label}"] = sim[:, j]
        return pd.DataFrame(cols)


def _trace(name, t, outputs, measured, simulated: Dict[str, np.ndarray]) -> Trace:
    """A trace restricted to the output channels the data measures (a steering model also
    outputs ``psi``, which a record may lack)."""
    keep = [j for j in range(len(outputs)) if np.isfinite(measured[:, j]).any()]
    return Trace(
        name,
        t,
        [outputs[j] for j in keep],
        measured[:, keep],
        {k: v[:, keep] for k, v in simulated.items()},
    )


def _plot_traces(traces: Sequence[Trace], title: str, ax=None):
    import matplotlib.pyplot as plt

    outputs = traces[0].outputs if traces else []
    if ax is None:
        fig, axes = plt.subplots(len(outputs), 1, sharex=True, squeeze=False, figsize=(8, 2.4 * max(1, len(outputs))))
        axes = axes[:, 0]
    else:
        axes = np.atleast_1d(ax)
        fig = axes[0].figure
    for tr in traces:
        for j, c in enumerate(outputs):
            a = axes[j]
            a.plot(tr.t, tr.measured[:, j], ".", ms=2, color="0.4", label=f"measured ({tr.name})")
            for label, sim in tr.simulated.items():
                a.plot(tr.t, sim[:, j], "-", lw=1.2, label=f"{label}")
            a.set_ylabel(c)
    if len(axes):
        axes[0].set_title(title)
        axes[0].legend(loc="best", fontsize="small")
        axes[-1].set_xlabel("t [s]")
    return fig


@dataclass
class Identification:
    """The result of :func:`identify`: the fields of the ``auv ident --json`` report of
    FORMATS.md (``model``, ``params``, ``std_errors``, ``fit_percent``, ``iterations``, and the
    compatible extensions ``intervals_95``, ``mse``, ``whiteness``...), how the fit started,
    and the validation traces behind ``fit_percent``."""

    model: str
    params: Dict[str, float]
    std_errors: Dict[str, float]
    fit_percent: Dict[str, float]
    iterations: List[Dict[str, float]]
    report: Dict[str, Any]
    start_method: str
    held_out: bool
    traces: List[Trace] = field(repr=False)
    #: The parameters that ended at one of their bounds (the bound, not the data, set them,
    #: and their ``std_errors`` do not hold there); ``identify`` also warns about each.
    at_bound: List[str] = field(default_factory=list)

    def to_dict(self) -> Dict[str, Any]:
        """The JSON report, as ``auv ident --json`` writes it."""
        return dict(self.report)

    def to_json(self, **kwargs) -> str:
        """The JSON report as text."""
        return json.dumps(self.report, **kwargs)

    def iterations_frame(self):
        """The iteration table (cost, gradient norm, step) as a DataFrame."""
        import pandas as pd

        return pd.DataFrame(self.iterations)

    def plot(self, ax=None):
        """Measured against simulated outputs on the validation data (matplotlib figure)."""
        return _plot_traces(self.traces, f"{self.model}: fit {_fmt_fit(self.fit_percent)}", ax)


@dataclass
class Diagnosis:
    """The result of :func:`diagnose`: the fields of the ``auv diagnose --json`` report of
    FORMATS.md (``model``, ``nominal``, ``symptoms``, ``findings``, ``extended``) and the
    held-out traces of the nominal and extended models."""

    model: str
    nominal: Dict[str, Any]
    symptoms: List[str]
    findings: List[Dict[str, Any]]
    extended: Dict[str, Any]
    report: Dict[str, Any]
    held_out: bool
    traces: List[Trace] = field(repr=False)

    @property
    def effects(self) -> List[str]:
        """The named effects, strongest first (empty when the model explains the data)."""
        return [f["effect"] for f in self.findings]

    def to_dict(self) -> Dict[str, Any]:
        """The JSON report, as ``auv diagnose --json`` writes it."""
        return dict(self.report)

    def to_json(self, **kwargs) -> str:
        """The JSON report as text."""
        return json.dumps(self.report, **kwargs)

    def plot(self, ax=None):
        """Measured, nominal and extended simulations on the held-out data (matplotlib)."""
        named = ", ".join(self.effects) or "no effect"
        return _plot_traces(self.traces, f"{self.model}: {named}", ax)


def _fmt_fit(fit: Mapping[str, float]) -> str:
    return ", ".join(f"{k} {v:.1f}%" for k, v in fit.items())


_NAMED_MODELS = ("steering", "diving", "speed", "lateral", "longitudinal")


def _model_arg(model: Any, params: Sequence[str]) -> "tuple[str, Any]":
    """``(model name, native vehicle or None)`` for the ``model`` argument: a model by name,
    or a 6-DOF vehicle (with the ``params`` to identify)."""
    if isinstance(model, str) and (model in _NAMED_MODELS or model.startswith("dof:")):
        if params:
            raise ValueError(f"`params` selects parameters of a vehicle; `{model}` is a model known by name")
        return model, None
    from auv._vehicle import load_vehicle

    looks_like_file = isinstance(model, str) and ("/" in model or model.endswith(".toml"))
    try:
        vehicle = load_vehicle(model)
    except _auv.VehicleError as e:
        if isinstance(model, str) and not looks_like_file:
            raise _auv.IdentificationError(
                f"unknown model `{model}`: expected steering, diving, speed, lateral, longitudinal, "
                f"dof:<axis>, or a 6-DOF vehicle ({e})"
            ) from None
        raise
    if not params:
        raise ValueError(
            f"a vehicle model ({vehicle.name}) needs `params`, the dotted paths of the parameters to identify, "
            "e.g. params=['damping.linear.N_r']"
        )
    return vehicle.name, vehicle._native


def identify(
    data: DataLike,
    model: Any = "steering",
    *,
    validate: Optional[DataLike] = None,
    u0: Optional[float] = None,
    start: Union[str, Sequence[float]] = "auto",
    train_fraction: float = 0.7,
    fixed: Sequence[str] = (),
    max_iterations: Optional[int] = None,
    rename: Optional[Mapping[str, str]] = None,
    units: Optional[Mapping[str, str]] = None,
    params: Sequence[str] = (),
    outputs: Sequence[str] = (),
) -> Identification:
    """Identifies a model from measured data, as ``auv ident`` does: a start (the HUGIN
    FIR -> ARX -> continuous-time procedure for ``steering``, else equation error), then
    Gauss-Newton output error with exact sensitivities, then validation.

    ``data`` and ``validate`` are a CSV path (FORMATS.md), a DataFrame or a dict of arrays with
    a time column ``t`` (s) and SNAME columns (NaN = missing), or a list of them (several
    experiments). Without ``validate`` the last ``1 - train_fraction`` of each experiment is
    held out. ``model`` is ``steering``, ``diving``, ``speed``, ``dof:<axis>``..., or a 6-DOF
    vehicle (a :class:`Vehicle`, a vehicle file path, a shipped name or a dict, as for
    :func:`load_vehicle`) together with ``params``, the dotted paths of the parameters to
    identify (``damping.linear.N_r``, ``current.speed_mps``...), fitted on ``outputs`` (default
    every rigid-body channel present). ``rename`` maps file columns to SNAME names, ``units``
    converts columns given in ``deg`` or ``rpm``. The GIL is released during the fit.

    >>> import numpy as np
    >>> t = np.arange(0.0, 200.0, 0.5)
    >>> delta = np.radians(10.0) * np.sign(np.sin(2 * np.pi * t / 40.0))
    >>> # A steering model v' = -v + 0.2 r + 0.5 d, r' = -0.1 v - 2 r - 3 d, simulated (Euler,
    >>> # 5 ms) and sampled at 2 Hz.
    >>> v = r = 0.0; vs, rs = [], []
    >>> for d in delta:
    ...     vs.append(v); rs.append(r)
    ...     for _ in range(100):
    ...         v, r = v + 0.005 * (-v + 0.2 * r + 0.5 * d), r + 0.005 * (-0.1 * v - 2 * r - 3 * d)
    >>> fit = auv.identify({"t": t, "v": vs, "r": rs, "delta_r": delta}, "steering", u0=1.5)
    >>> round(fit.params["b2"], 1), round(fit.params["a22"], 1)
    (-3.0, -2.0)
    >>> fit.fit_percent["r"] > 99.0
    True
    """
    rename = dict(rename or {})
    units = dict(units or {})
    exps = _experiments(data, "data", rename, units)
    val = _experiments(validate, "validate", rename, units) if validate is not None else None
    start_arg = start if isinstance(start, str) else [float(x) for x in start]
    name, vehicle = _model_arg(model, params)
    report_json, start_method, held_out, runs = _auv.identify_model(
        exps,
        name,
        val,
        u0,
        start_arg,
        float(train_fraction),
        list(fixed),
        max_iterations,
        vehicle,
        list(params),
        list(outputs),
    )
    rep = json.loads(report_json)
    traces = [_trace(n, t, list(o), m, {"model": s}) for (n, t, o, m, s) in runs]
    at_bound = list(rep.get("at_bound", []))
    for name in at_bound:
        warnings.warn(
            f"{name} = {rep['params'][name]} is at a bound of the parameter: the data drive it "
            "past the bound, so the bound, not the data, set it, and its std error does not hold; "
            f"check the model, or hold it with fixed=[{name!r}]",
            AtBoundWarning,
            stacklevel=2,
        )
    return Identification(
        model=rep["model"],
        params=dict(rep["params"]),
        std_errors=dict(rep["std_errors"]),
        fit_percent=dict(rep["fit_percent"]),
        iterations=list(rep["iterations"]),
        report=rep,
        start_method=start_method,
        held_out=held_out,
        traces=traces,
        at_bound=at_bound,
    )


def diagnose(
    data: DataLike,
    model: Any = "steering",
    *,
    validate: Optional[DataLike] = None,
    u0: Optional[float] = None,
    train_fraction: float = 0.7,
    effects: Optional[Sequence[str]] = None,
    max_findings: Optional[int] = None,
    threads: int = 0,
    rename: Optional[Mapping[str, str]] = None,
    units: Optional[Mapping[str, str]] = None,
    params: Sequence[str] = (),
    outputs: Sequence[str] = (),
    command_timing: bool = True,
) -> Diagnosis:
    """Diagnoses a model on measured data, as ``auv diagnose`` does: fits the nominal model,
    describes what its simulation of held-out data gets wrong (``symptoms``), tries every
    applicable effect of FORMATS.md (``surge_speed_variation``, ``actuator_saturation``,
    ``ocean_current``...) as an extension, and keeps those that improve the held-out fit
    significantly (``findings``, strongest first), giving the ``extended`` model.

    Data and model arguments (a 6-DOF vehicle with ``params`` included) as for
    :func:`identify`. ``effects`` restricts the candidates by name;
    ``threads`` for the candidate fits (0: all cores). ``command_timing=False`` simulates
    logged command switches at their rows instead of placing them inside their sample
    intervals. A finding of an effect on one actuator names it (``finding["actuator"]``, e.g.
    ``"delta_r"``). The GIL is released while it runs.
    """
    rename = dict(rename or {})
    units = dict(units or {})
    exps = _experiments(data, "data", rename, units)
    val = _experiments(validate, "validate", rename, units) if validate is not None else None
    name, vehicle = _model_arg(model, params)
    report_json, held_out, runs = _auv.diagnose_model(
        exps,
        name,
        val,
        u0,
        float(train_fraction),
        max_findings,
        list(effects) if effects is not None else None,
        int(threads),
        vehicle,
        list(params),
        list(outputs),
        bool(command_timing),
    )
    rep = json.loads(report_json)
    traces = [_trace(n, t, list(o), m, {"nominal": sn, "extended": se}) for (n, t, o, m, sn, se) in runs]
    return Diagnosis(
        model=rep["model"],
        nominal=rep["nominal"],
        symptoms=list(rep["symptoms"]),
        findings=list(rep["findings"]),
        extended=rep["extended"],
        report=rep,
        held_out=held_out,
        traces=traces,
    )
