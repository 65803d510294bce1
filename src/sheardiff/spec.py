"""The canonical run specification: physics parameters plus run control, defaults filled in.

A run is reproducible from its :class:`RunSpec` (and the code version). :meth:`RunSpec.from_inputs`
accepts what a caller may write (``St`` or ``tau_p``, ints for floats, numpy scalars, a partial
dict) and returns the one normalised spec: equal runs give equal :meth:`RunSpec.inputs` and hence
equal store keys (``sheardiff.store.run_key``), from the CLI and from Python alike. Options that
do not change the result (progress bars, checkpoint files and intervals, trajectory files and their
frame intervals) are not part of a spec.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from .params import ParameterError, SimParams, _check

__all__ = ["RunControl", "RunSpec", "NON_RESULT_OPTIONS"]

#: ``simulate`` options that never change a result (excluded from specs and keys).
NON_RESULT_OPTIONS = ("progress", "checkpoint", "checkpoint_every", "trajectory", "trajectory_every",
                      "trajectory_transient", "analysis_thread")


def _number(name: str, value, integer: bool = False, optional: bool = False):
    """``float(value)`` (or ``int``) for a numeric input; anything else is a ParameterError."""
    if value is None and optional:
        return None
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        kind = "an integer" if integer else "a number"
        raise ParameterError(f"{name} must be {kind}; got {value!r}")
    if integer:
        if not float(value).is_integer():
            raise ParameterError(f"{name} must be an integer; got {value!r}")
        return int(value)
    value = float(value)
    _check(not math.isnan(value), f"{name} must be a number; got nan")
    return value


@dataclass(frozen=True)
class RunControl:
    """How a run is driven and analysed (everything beyond the physics of :class:`SimParams`).

    transient_collisions : collisions per particle the transient lasts at least. [-]
    transient_tau_p : relaxation times the transient lasts at least (ignored for tau_p = inf). [-]
    samples_per_tau : samples per ``min(tau_p, tau_c)`` in the averaging window (at least one
        per step). [-]
    max_collisions_factor : averaging stops after this many times ``collisions_per_particle``
        even without a diffusive MSD window. [-]
    max_transient_factor : the transient stops after this many times ``collisions_per_particle``
        even without a plateau. [-]
    block_length : multi-tau points per level (MSD, VACF). [-]
    n_groups : particle groups for the MSD / Green-Kubo error bars. [-]
    velocity_bins : bins of the velocity pdf. [-]
    freeze_factor : a phase ends after ``freeze_factor * max(tau_c, tau_p)`` without any
        collision. [-]
    correlation_samples_per_tau : samples per ``min(tau_p, tau_c)`` fed to the correlators
        (MSD, VACF, Green-Kubo; every sample when the window's samples are coarser). The
        Green-Kubo integral comes from the displacement-velocity correlation, exact at any
        sampling, so the correlators need not resolve the velocity decay. [-]
    max_tracked : the correlators (MSD, VACF, Green-Kubo) follow the first ``max_tracked``
        particles (all of a paper-sized box; bounds the memory of a million-particle run). [-]
    """

    transient_collisions: float = 20.0
    transient_tau_p: float = 3.0
    samples_per_tau: float = 10.0
    max_collisions_factor: float = 20.0
    max_transient_factor: float = 20.0
    block_length: int = 16
    n_groups: int = 8
    velocity_bins: int = 101
    freeze_factor: float = 100.0
    correlation_samples_per_tau: float = 2.5
    max_tracked: int = 65536

    def __post_init__(self):
        for f in dataclasses.fields(self):
            object.__setattr__(self, f.name, _number(f.name, getattr(self, f.name), integer=f.type == "int"))
        _check(self.transient_collisions >= 0, f"transient_collisions must be >= 0; got {self.transient_collisions}")
        _check(self.transient_tau_p >= 0, f"transient_tau_p must be >= 0; got {self.transient_tau_p}")
        _check(self.samples_per_tau >= 1, f"samples_per_tau must be >= 1; got {self.samples_per_tau}")
        _check(self.max_collisions_factor >= 1, f"max_collisions_factor must be >= 1; got {self.max_collisions_factor}")
        _check(self.max_transient_factor >= 1, f"max_transient_factor must be >= 1; got {self.max_transient_factor}")
        _check(self.block_length >= 4, f"block_length must be an integer >= 4; got {self.block_length}")
        _check(self.n_groups >= 2, f"n_groups must be an integer >= 2; got {self.n_groups}")
        _check(self.velocity_bins >= 1, f"velocity_bins must be an integer >= 1; got {self.velocity_bins}")
        _check(self.freeze_factor > 0 and math.isfinite(self.freeze_factor),
               f"freeze_factor must be a finite number > 0; got {self.freeze_factor}")
        _check(self.correlation_samples_per_tau > 0 and math.isfinite(self.correlation_samples_per_tau),
               f"correlation_samples_per_tau must be a finite number > 0; got {self.correlation_samples_per_tau}")
        _check(self.max_tracked >= 2, f"max_tracked must be an integer >= 2; got {self.max_tracked}")


_PARAM_FIELDS = {f.name: f for f in dataclasses.fields(SimParams) if f.init}
_CONTROL_FIELDS = {f.name: f for f in dataclasses.fields(RunControl)}
_INTEGER_PARAMS = ("seed",)
_OPTIONAL_PARAMS = ("St", "tau_p", "max_time", "dt", "tc_time", "T0", "shell_width")
_TEXT_PARAMS = ("dt_rule", "start", "integrator")


@dataclass(frozen=True)
class RunSpec:
    """One run: :class:`SimParams` (physics, validated) and :class:`RunControl`."""

    params: SimParams
    control: RunControl = RunControl()

    @classmethod
    def from_inputs(cls, inputs: dict | None = None, **kwargs) -> "RunSpec":
        """Validate and normalise a partial input dict (unknown names are a ParameterError)."""
        given = dict(inputs or {})
        given.update(kwargs)
        for name in NON_RESULT_OPTIONS:
            given.pop(name, None)
        unknown = sorted(set(given) - set(_PARAM_FIELDS) - set(_CONTROL_FIELDS))
        _check(not unknown, f"unknown input(s) {', '.join(unknown)}; known: "
               f"{', '.join(list(_PARAM_FIELDS) + list(_CONTROL_FIELDS))}")
        _check(given.get("phi") is not None, "phi is required: phi in (0, 0.45]")
        p = {}
        for name, value in given.items():
            if name not in _PARAM_FIELDS:
                continue
            if name in _TEXT_PARAMS:
                _check(isinstance(value, str) or (name == "start" and value is None),
                       f"{name} must be a string; got {value!r}")
                p[name] = value
            else:
                p[name] = _number(name, value, integer=name in _INTEGER_PARAMS, optional=name in _OPTIONAL_PARAMS)
        # St and tau_p describe the same input: keep the one that is primary for this shear rate
        shear = p.get("shear_rate", _PARAM_FIELDS["shear_rate"].default)
        if p.get("St") is not None and p.get("tau_p") is not None:  # both: a summary's inputs fed back
            consistent = (math.isclose(p["St"], p["tau_p"] * shear, rel_tol=1e-12) if shear > 0
                          else math.isinf(p["St"]))
            _check(consistent, "give either St or tau_p, not both")
            p.pop("tau_p" if shear > 0 else "St")
        params = SimParams(**p)
        if params.shear_rate > 0 and "tau_p" in p:  # canonical form with shear: St
            params = dataclasses.replace(params, St=float(params.St), tau_p=None, dt=params.dt)
        control = RunControl(**{k: v for k, v in given.items() if k in _CONTROL_FIELDS})
        return cls(params=params, control=control)

    def inputs(self) -> dict:
        """Every input, defaults filled in, ``St`` and ``tau_p`` both (JSON-friendly; ``inf`` kept
        as a float); the dict can be fed back to :func:`sheardiff.simulate` to run the same run."""
        d = self.params.inputs()
        d.update(dataclasses.asdict(self.control))
        return d

    def key_inputs(self) -> dict:
        """:meth:`inputs` without the derived one of ``St``/``tau_p`` (``tau_p`` with shear, ``St``
        without), without ``tc_time`` when it is 0 (the TC model off gives the plain model bit for
        bit, so such runs keep their keys), without ``integrator`` when it is ``"split"``, and with ``start`` only for a hot or theory start (a cold start is
        ``T0 = 0``, a given one ``T0 > 0``): the canonical content of a store key."""
        d = self.inputs()
        d.pop("tau_p" if self.params.shear_rate > 0 else "St")
        if d.get("tc_time") == 0.0:  # TC off is the plain model: the same key as before tc_time existed
            d.pop("tc_time")
        if d.get("integrator") == "split":  # the integrator of every run from before the option
            d.pop("integrator")
        # ``start`` is said only where ``T0`` alone does not say it (a hot or theory start): the keys of cold
        # starts and of explicit T0 stay those of runs from before the start option
        if d["start"] == ("cold" if not d["T0"] else "given"):
            d.pop("start")
        return d
