"""bubbly: cell bulging and extrusion at topological defects in curved epithelia.

The continuum calculator (``core``, ``tip_vm``, ``tip``, ``screened``, ``critical``, ``landscape``)
and discrete vertex-model shells (``Shell``, ``relax``), from the Rust library through the same
calls as the ``bubbly`` CLI: keyword arguments are named like the CLI's flags and every result
equals the CLI's ``--json`` report.

Units: lateral tension Γ_l = 1 and cell volume V = 1, so tensions are in units of Γ_l, lengths
in V^(1/3), energies in Γ_l V^(2/3); angles in degrees.

Bad input raises ``ValueError`` with the CLI's message (it names the flag, ``--gamma`` for the
``gamma`` argument). A run that did not converge warns ``NotConverged`` (``on_unconverged="warn"``,
the default), raises ``NotConvergedError`` (``"raise"``) or stays silent (``"ignore"``); its
result always says ``converged``.
"""

from __future__ import annotations

import json
import math
import os
import warnings
from typing import Any, Callable, Optional, Sequence, Union

import numpy as np

from . import _native

__version__ = _native.__version__

__all__ = [
    "NotConverged", "NotConvergedError", "Result", "core", "tip_vm", "tip", "screened",
    "critical", "landscape", "Landscape", "Shell", "ShellReport", "relax", "relax_options",
    "write_vtp", "write_fe",
]


class NotConverged(UserWarning):
    """A minimisation stopped before its convergence test held (the CLI's exit code 3)."""


class NotConvergedError(RuntimeError):
    """Raised instead of the ``NotConverged`` warning with ``on_unconverged="raise"``."""


class Result:
    """A frozen report: attribute access to its fields (nested ones too), ``to_dict()``.

    ``input`` holds the inputs as given, ``version`` the library version; the other attributes
    are the CLI's ``result`` fields.
    """

    __slots__ = ("_d",)

    def __init__(self, d: dict):
        object.__setattr__(self, "_d", d)

    def __getattr__(self, k: str) -> Any:
        try:
            v = self._d[k]
        except KeyError:
            raise AttributeError(k) from None
        return Result(v) if isinstance(v, dict) else v

    def __getitem__(self, k: str) -> Any:
        return self.__getattr__(k)

    def __setattr__(self, k: str, v: Any) -> None:
        raise AttributeError("bubbly results are frozen")

    def __dir__(self):
        return list(self._d)

    def __repr__(self) -> str:
        return f"Result({json.dumps(self._d, indent=1, default=_plain)})"

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Result):
            return False
        return json.dumps(self._d, sort_keys=True, default=_plain) == json.dumps(
            other._d, sort_keys=True, default=_plain)

    def to_dict(self) -> dict:
        """The fields as plain (nested) dicts and lists: numpy arrays become lists."""
        return json.loads(json.dumps(self._d, default=_plain))


def _plain(v: Any) -> Any:
    """numpy arrays and scalars as JSON's lists and numbers (NaN as None), paths as strings."""
    if isinstance(v, np.ndarray):
        return [None if isinstance(x, float) and not math.isfinite(x) else x for x in v.tolist()]
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, os.PathLike):
        return os.fspath(v)
    raise TypeError(f"Object of type {type(v).__name__} is not JSON serializable")


_UNCONVERGED = ("warn", "raise", "ignore")


def _check_policy(on_unconverged: str) -> None:
    if on_unconverged not in _UNCONVERGED:
        raise ValueError(f"on_unconverged must be one of {_UNCONVERGED}, got {on_unconverged!r}")


def _converged_or(why: Optional[str], on_unconverged: str) -> None:
    if why is None or on_unconverged == "ignore":
        return
    if on_unconverged == "raise":
        raise NotConvergedError(why)
    warnings.warn(why, NotConverged, stacklevel=3)


def _report(text: str) -> Result:
    env = json.loads(text)
    d = dict(env["result"])
    d["input"] = env["input"]
    d["version"] = env["version"]
    return Result(d)


def _model(n, gamma, gamma_a, gamma_b, r0, free_cap, k_ico, formulas, bndry_faces, cap_tol):
    opts = {"r0": r0, "free_cap": free_cap, "k_ico": k_ico, "formulas": formulas,
            "bndry_faces": bndry_faces}
    for k, v in opts.items():
        _choice(k, v, _OPTIONS[k])
    return {
        "n": _int("n", n), "gamma": _num("gamma", gamma),
        "gamma_a": _opt_num("gamma_a", gamma_a), "gamma_b": _opt_num("gamma_b", gamma_b),
        "options": opts, "cap_tol": _num("cap_tol", cap_tol),
    }


def _flag(name: str) -> str:
    return "--" + name.replace("_", "-")


def _num(name: str, v: Any) -> float:
    """A finite number, checked here: JSON cannot carry NaN or inf to the library's checks."""
    try:
        x = float(v)
    except (TypeError, ValueError):
        raise ValueError(f"{_flag(name)} must be a number, got {v!r}") from None
    if not math.isfinite(x):
        raise ValueError(f"{_flag(name)} must be a finite number, got {x}")
    return x


def _opt_num(name: str, v: Any) -> Optional[float]:
    return None if v is None else _num(name, v)


def _int(name: str, v: Any, lo: int = 0) -> int:
    """An integer >= lo (a float with a fraction is refused, as the CLI refuses "5.5")."""
    if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
        raise ValueError(f"invalid value {v!r} for '{_flag(name)}': expected an integer")
    if isinstance(v, (float, np.floating)) and not float(v).is_integer():
        raise ValueError(f"invalid value '{v}' for '{_flag(name)}': expected an integer")
    if int(v) < lo:
        raise ValueError(f"invalid value '{int(v)}' for '{_flag(name)}': expected an integer >= {lo}")
    return int(v)


def _choice(name: str, v: Any, values: Sequence[str]) -> Any:
    """One of the CLI's values for the flag (None: its default)."""
    if v is not None and v not in values:
        raise ValueError(f"invalid value {v!r} for '{_flag(name)}'; possible values: "
                         + ", ".join(values))
    return v


_OPTIONS = {"r0": ("mid", "apical", "basal"), "free_cap": ("basal", "apical"),
            "k_ico": ("in-bending", "off", "in-young", "in-kappa"),
            "formulas": ("corrected", "printed"), "bndry_faces": ("n", "five")}


def _call(name: str, inp: dict, on_unconverged: str) -> Result:
    _check_policy(on_unconverged)
    text, why = _native.continuum(name, json.dumps(inp, allow_nan=True))
    _converged_or(why, on_unconverged)
    return _report(text)


_OPTS_DOC = """
    Options (the paper's ambiguous readings; README, "Options"): r0 ("mid", "apical", "basal"),
    free_cap ("basal", "apical"), k_ico ("in-bending", "off", "in-young", "in-kappa"),
    formulas ("corrected", "printed"), bndry_faces ("n", "five"), cap_tol (1e-14)."""


def core(*, half_angle_deg: float, a: float, n: int = 5, gamma: float = 0.9,
         gamma_a: Optional[float] = None, gamma_b: Optional[float] = None, r0: str = "mid",
         free_cap: str = "basal", k_ico: str = "in-bending", formulas: str = "corrected",
         bndry_faces: str = "n", cap_tol: float = 1e-14) -> Result:
    """E_core of a defect cell at one (δ/2 in degrees, apical edge a in V^(1/3)).

    Returns feasible, energy (Γ_l V^(2/3)), h_a, h_b, b, volume, a_max (or reason if infeasible).
    """
    inp = _model(n, _num("gamma", gamma), gamma_a, gamma_b, r0, free_cap, k_ico, formulas,
                 bndry_faces, cap_tol)
    inp.update(half_angle_deg=_num("half_angle_deg", half_angle_deg), a=_num("a", a))
    return _call("core", inp, "ignore")


def tip_vm(*, n: int = 5, gamma: float = 0.9, gamma_a: Optional[float] = None,
           gamma_b: Optional[float] = None, r0: str = "mid", free_cap: str = "basal",
           k_ico: str = "in-bending", formulas: str = "corrected", bndry_faces: str = "n",
           cap_tol: float = 1e-14) -> Result:
    """The VM reference at an icosahedral tip: half_angle_deg, a, b, r_b, energy, area_ratio,
    collapsed."""
    return _call("tip_vm", _model(n, _num("gamma", gamma), gamma_a, gamma_b, r0, free_cap, k_ico,
                                  formulas, bndry_faces, cap_tol), "ignore")


def tip(*, n: int = 5, gamma: float = 0.9, gamma_a: Optional[float] = None,
        gamma_b: Optional[float] = None, r0: str = "mid", free_cap: str = "basal",
        k_ico: str = "in-bending", formulas: str = "corrected", bndry_faces: str = "n",
        cap_tol: float = 1e-14, on_unconverged: str = "warn") -> Result:
    """A bubbly defect at an icosahedral tip: vm_reference, local_min (δ/2 in degrees, a,
    delta_e, outer_area, …), extruded_delta_e, fully_bulged, converged."""
    return _call("tip", _model(n, _num("gamma", gamma), gamma_a, gamma_b, r0, free_cap, k_ico,
                               formulas, bndry_faces, cap_tol), on_unconverged)


def screened(*, n: int = 5, gamma: float = 0.9, gamma_a: Optional[float] = None,
             gamma_b: Optional[float] = None, gamma_defect: Optional[float] = None,
             rbg_over_h: float = 5.0, line_tension: float = 0.0, r0: str = "mid",
             free_cap: str = "basal", k_ico: str = "in-bending", formulas: str = "corrected",
             bndry_faces: str = "n", cap_tol: float = 1e-14,
             on_unconverged: str = "warn") -> Result:
    """A defect with its own tension Γ_defect in a curvature-screened sphere (R_bg in units of
    h̃); the line scene with line_tension > 0 (units of Γ_l V^(1/3)). Fields as for ``tip``."""
    inp = _model(n, _num("gamma", gamma), gamma_a, gamma_b, r0, free_cap, k_ico, formulas,
                 bndry_faces, cap_tol)
    inp.update(gamma_defect=_opt_num("gamma_defect", gamma_defect),
               rbg_over_h=_num("rbg_over_h", rbg_over_h),
               line_tension=_num("line_tension", line_tension))
    return _call("screened", inp, on_unconverged)


def critical(n: int = 5, gamma: float = 0.9, rbg_over_h: Union[float, Sequence[float], np.ndarray] = 5.0,
             *, tol: float = 1e-6, gamma_a: Optional[float] = None,
             gamma_b: Optional[float] = None, r0: str = "mid", free_cap: str = "basal",
             k_ico: str = "in-bending", formulas: str = "corrected", bndry_faces: str = "n",
             cap_tol: float = 1e-14) -> Result:
    """Γ_defect^crit (units of Γ_l) below which the bulged minimum gives way (screened scene).

    ``rbg_over_h`` a float: gamma_defect_crit, bracket, last_bulged_*; an array: a curve, with
    ``rbg_over_h`` and ``gamma_defect_crit`` as numpy arrays (and ``curve``, ``min``, ``max``).
    Where the bulged minimum never gives way, gamma_defect_crit is None (NaN in the arrays) and
    ``why`` says so.
    """
    arr = np.atleast_1d(np.asarray(rbg_over_h, dtype=float))
    if arr.ndim != 1 or arr.size == 0:
        raise ValueError("--rbg-over-h must be a number or a 1-D array of numbers")
    inp = _model(n, _num("gamma", gamma), gamma_a, gamma_b, r0, free_cap, k_ico, formulas,
                 bndry_faces, cap_tol)
    inp.update(rbg_over_h=[_num("rbg_over_h", x) for x in arr], tol=_num("tol", tol))
    r = _call("critical", inp, "ignore")
    if np.ndim(rbg_over_h) == 0:
        return r
    d = r.to_dict()
    if "curve" in d:
        d["rbg_over_h"] = np.array([p["rbg_over_h"] for p in d["curve"]])
        d["gamma_defect_crit"] = np.array([np.nan if p["gamma_defect_crit"] is None
                                           else p["gamma_defect_crit"] for p in d["curve"]])
    else:  # one-element array
        d["rbg_over_h"] = arr.copy()
        g = d["gamma_defect_crit"]
        d["gamma_defect_crit"] = np.array([np.nan if g is None else g])
    return Result(d)


class Landscape:
    """E(δ/2, a) on a grid. ``half_angle_deg`` (nh,) and ``a`` (na,) are the axes; ``energy`` and
    ``delta_e`` are (nh, na) float64 masked arrays (masked where infeasible; no NaN), ``feasible``
    a (nh, na) bool array; ``reference_energy`` the VM reference (None for the core scene);
    ``report`` the CLI's report."""

    def __init__(self, report: Result, h: np.ndarray, a: np.ndarray, e: np.ndarray):
        self.report = report
        self.half_angle_deg = h
        self.a = a
        self.feasible = ~np.isnan(e)
        filled = np.where(self.feasible, e, 0.0)
        self.energy = np.ma.MaskedArray(filled, mask=~self.feasible)
        ref = report.reference_energy
        self.reference_energy = ref
        self.delta_e = (np.ma.MaskedArray(filled - ref, mask=~self.feasible)
                        if ref is not None else None)

    def to_frame(self):
        """The CLI's CSV as a pandas DataFrame: half_angle_deg, a, feasible (0/1), energy,
        delta_e (NaN where infeasible)."""
        import pandas as pd
        hh, aa = np.meshgrid(self.half_angle_deg, self.a, indexing="ij")
        e = np.where(self.feasible, self.energy.data, np.nan)
        de = (e - self.reference_energy) if self.reference_energy is not None else np.full_like(e, np.nan)
        return pd.DataFrame({
            "half_angle_deg": hh.ravel(), "a": aa.ravel(),
            "feasible": self.feasible.ravel().astype(np.int64),
            "energy": e.ravel(), "delta_e": de.ravel(),
        })


def _axis(name: str, v) -> Optional[tuple]:
    if v is None:
        return None
    x = np.asarray(v, dtype=float)
    if x.ndim != 1 or x.size < 2:
        raise ValueError(f"--{name.replace('_', '-')} must be a 1-D array of at least 2 values")
    step = np.diff(x)
    if not np.allclose(step, step[0], rtol=1e-9, atol=1e-12) or step[0] <= 0:
        raise ValueError(f"--{name.replace('_', '-')} must be evenly spaced and increasing")
    return float(x[0]), float(x[-1]), int(x.size)


def landscape(scene: str = "tip", *, gamma: float = 0.9, n: int = 5,
              half_angle_deg=None, a=None, grid: tuple = (201, 201),
              gamma_a: Optional[float] = None, gamma_b: Optional[float] = None,
              gamma_defect: Optional[float] = None, rbg_over_h: float = 5.0,
              line_tension: float = 0.0, r0: str = "mid", free_cap: str = "basal",
              k_ico: str = "in-bending", formulas: str = "corrected", bndry_faces: str = "n",
              cap_tol: float = 1e-14, force: bool = False, as_frame: bool = False):
    """An energy landscape of ``scene`` ("core", "tip", "screened", "line").

    The axes: ``half_angle_deg`` (degrees) and ``a`` as evenly spaced numpy arrays, or None for
    the scene's whole domain with ``grid`` = (points along δ/2, points along a). Returns a
    ``Landscape`` or, with ``as_frame=True``, its DataFrame.
    """
    inp = _model(n, _num("gamma", gamma), gamma_a, gamma_b, r0, free_cap, k_ico, formulas,
                 bndry_faces, cap_tol)
    _choice("scene", scene, ("core", "tip", "screened", "line"))
    inp.update(gamma_defect=_opt_num("gamma_defect", gamma_defect),
               rbg_over_h=_num("rbg_over_h", rbg_over_h),
               line_tension=_num("line_tension", line_tension), scene=scene, force=bool(force))
    nh, na = _int("grid", grid[0]), _int("grid", grid[1])
    h = _axis("half_angle_deg", half_angle_deg)
    if h is not None:
        inp["half_angle_deg"], nh = [h[0], h[1]], h[2]
    ea = _axis("a", a)
    if ea is not None:
        inp["a"], na = [ea[0], ea[1]], ea[2]
    inp["grid"] = [nh, na]
    text, hs, es, e = _native.landscape(json.dumps(inp))
    l = Landscape(_report(text), np.asarray(hs), np.asarray(es),
                  np.asarray(e, dtype=float).reshape(len(hs), len(es)))
    return l.to_frame() if as_frame else l


class Shell:
    """A shell to relax: ``Shell.caspar_klug(t1, t2)``, ``Shell.random(n, seed)``,
    ``Shell.from_fe(path)`` (a Surface Evolver datafile of a monolayer), ``Shell.from_vtp(path)``
    (bubbly's VM or BVM .vtp), ``Shell.from_json(path)`` (a checkpoint or pipeline result). A BVM
    mesh whose collapses or scutoid splits changed its topology starts a "bvm" run at its mesh
    (the result's ``vm_energy`` is None: there is no VM start)."""

    def __init__(self, fields: dict, label: str):
        self._fields = fields
        self.label = label
        # Checked now, as the CLI checks its flags before any work (a file is read and parsed).
        _native.check_shell(json.dumps({"model": "bvm", **fields}))

    @classmethod
    def caspar_klug(cls, t1: int, t2: int = 0) -> "Shell":
        ok = all(isinstance(t, (int, np.integer)) and not isinstance(t, bool) and t >= 0
                 for t in (t1, t2))
        if not ok:
            raise ValueError(f"--ck expects non-negative integers T1,T2, got '{t1},{t2}'")
        return cls({"ck": [int(t1), int(t2)]}, f"ck {t1},{t2}")

    @classmethod
    def random(cls, n: int, seed: int = 1) -> "Shell":
        return cls({"random": _int("random", n), "seed": _int("seed", seed)},
                   f"random {n} seed {seed}")

    @classmethod
    def from_fe(cls, path) -> "Shell":
        """Read now: a missing or bad file raises ValueError naming it."""
        return cls({"from_fe": str(path)}, f"file {path}")

    @classmethod
    def from_vtp(cls, path) -> "Shell":
        """Read now: a missing or bad file raises ValueError naming it."""
        return cls({"from_vtp": str(path)}, f"file {path}")

    @classmethod
    def from_json(cls, path) -> "Shell":
        """Read now: a missing or bad file raises ValueError naming it."""
        return cls({"from_json": str(path)}, f"file {path}")

    def __repr__(self) -> str:
        return f"Shell({self.label})"


class ShellReport:
    """A relaxed shell. ``result`` is the CLI's report (``energy``, ``converged``, ``message``,
    and for the BVM ``levels``); ``cells`` the per-cell measurements (a DataFrame with pandas, a
    dict of arrays without; ``half_angle_deg`` in degrees); the mesh as numpy arrays: ``vertices``
    (N, 3) float64, ``triangles`` (T, 3) int64, ``cell_id`` (T,) int64 (−1: none) and
    ``face_type`` (T,) int64 (0 apical, 1 basal, 2 lateral)."""

    def __init__(self, text: str, native):
        self.result = _report(text)
        self._native = native
        x, t, c, k = native.arrays()
        self.vertices = np.asarray(x, dtype=float).reshape(-1, 3)
        self.triangles = np.asarray(t, dtype=np.int64).reshape(-1, 3)
        self.cell_id = np.asarray(c, dtype=np.int64)
        self.face_type = np.asarray(k, dtype=np.int64)

    @property
    def energy(self) -> float:
        return self.result.energy

    @property
    def converged(self) -> bool:
        return self.result.converged

    @property
    def termination(self) -> str:
        return self.result.message

    @property
    def levels(self):
        d = self.result.to_dict()
        return d.get("levels", [])

    @property
    def cells(self):
        rows = json.loads(self._native.cells())
        cols = {k: np.array([r[k] for r in rows]) for k in (rows[0] if rows else {})}
        try:
            import pandas as pd
        except ImportError:
            return cols
        return pd.DataFrame(cols)

    def write_vtp(self, path) -> None:
        """VTK XML PolyData (.vtp, ParaView) with cell_id, neighbours, face_type."""
        self._native.write_vtp(str(path))

    def write_fe(self, path) -> None:
        """A Surface Evolver datafile (the same energy in Evolver)."""
        self._native.write_fe(str(path))


def relax_options() -> tuple:
    """The names ``relax`` takes as option keywords: the fields of the library's shell input
    (``bubbly shell``'s flags in snake_case), read from the library itself."""
    return tuple(_native.shell_fields())


# Set by the Shell constructors, so not relax() keywords.
_SHELL_KEYS = ("ck", "random", "seed", "from_fe", "from_vtp", "from_json")


def relax(shell: Shell, model: str = "vm", *,
          checkpoint=None, resume: bool = False, checkpoint_every: float = 30.0,
          progress: Optional[Callable[[int, int, float, float], Any]] = None,
          progress_every: int = 100, on_unconverged: str = "warn", **options) -> ShellReport:
    """Relax ``shell`` as a vertex model (``model="vm"``) or bubbly vertex model (``"bvm"``) at
    fixed cell volumes V = 1, as ``bubbly shell`` does with the same flags: each option keyword is
    a flag's snake_case name (``relax_options()`` lists them; an unset one takes the CLI's
    default), its value the flag's (``tangential="average-all"``, ``flat="hexagons"``,
    ``cell_attributes=path``), and the library checks them: an unknown keyword raises TypeError
    naming it, a bad value ValueError naming its flag. For example ``gamma`` Γ (units of Γ_l),
    ``refine`` BVM levels after level 0, ``bending`` κ_if, ``lumen_ratio`` V/V_VM,
    ``line_tension`` τ on basal junctions, ``gamma_defect`` the pentagons' tension, ``method``
    "lbfgs", "newton", "auto", "newton-or-lbfgs", ``tangential`` "average-all" (default:
    regularised from level 1), "average", "every-level" or "free", ``collapses`` (default True for
    the BVM), ``topology`` "fixed", "t1" or "scutoid", ``cell_tensions`` a CSV of cell,gamma_a,gamma_b lines,
    ``cell_attributes`` a CSV whose header names cell and any of gamma_a, gamma_b, kappa_if, flat
    (an empty field: the run's default for that cell; see docs/shells.md), ``flat`` and
    ``bending_cells`` a class of cells ("hexagons") or cell indices ("0,7,12" or [0, 7, 12]),
    ``flat_below`` the level from which ``flat``'s cells turn curved, ``remesh``. Besides: ``checkpoint`` a file saved after
    every level, ``resume`` from it, ``checkpoint_every`` seconds inside a plain level.

    ``progress(level, iteration, energy, grad_norm)`` is called every ``progress_every``
    iterations and at the end of every stage (level −1: the VM start), whichever minimiser runs.
    The GIL is released while the shell relaxes.
    """
    _check_policy(on_unconverged)
    if model not in ("vm", "bvm"):
        raise ValueError(f"--model must be 'vm' or 'bvm', got {model!r}")
    for k, v in options.items():
        if k in _SHELL_KEYS:
            raise TypeError(f"relax() got an unexpected keyword argument {k!r} (the shell's: "
                            "give it to Shell.caspar_klug, Shell.random or Shell.from_*)")
        # JSON cannot carry NaN or inf to the library's checks.
        if isinstance(v, (float, np.floating)) and not math.isfinite(v):
            raise ValueError(f"{_flag(k)} must be a finite number, got {float(v)}")
    inp = {**shell._fields, "model": model, **options}
    text, why, native = _native.relax(
        json.dumps(inp, default=_plain), progress, _int("progress_every", progress_every, 1),
        None if checkpoint is None else str(checkpoint), bool(resume),
        _num("checkpoint_every", checkpoint_every))
    _converged_or(why, on_unconverged)
    return ShellReport(text, native)


def write_vtp(report: ShellReport, path) -> None:
    """``report.write_vtp(path)``."""
    report.write_vtp(path)


def write_fe(report: ShellReport, path) -> None:
    """``report.write_fe(path)``."""
    report.write_fe(path)
