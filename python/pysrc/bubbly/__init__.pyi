# Type stubs of bubbly (units: Γ_l = 1, V = 1; tensions in Γ_l, lengths in V^(1/3), energies in
# Γ_l V^(2/3), angles in degrees).
from typing import Any, Callable, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

__version__: str

class NotConverged(UserWarning): ...
class NotConvergedError(RuntimeError): ...

class Result:
    input: dict
    version: str
    def __getattr__(self, k: str) -> Any: ...
    def __getitem__(self, k: str) -> Any: ...
    def to_dict(self) -> dict: ...

def core(*, half_angle_deg: float, a: float, n: int = 5, gamma: float = 0.9,
         gamma_a: Optional[float] = None, gamma_b: Optional[float] = None, r0: str = "mid",
         free_cap: str = "basal", k_ico: str = "in-bending", formulas: str = "corrected",
         bndry_faces: str = "n", cap_tol: float = 1e-14) -> Result: ...
def tip_vm(*, n: int = 5, gamma: float = 0.9, gamma_a: Optional[float] = None,
           gamma_b: Optional[float] = None, r0: str = "mid", free_cap: str = "basal",
           k_ico: str = "in-bending", formulas: str = "corrected", bndry_faces: str = "n",
           cap_tol: float = 1e-14) -> Result: ...
def tip(*, n: int = 5, gamma: float = 0.9, gamma_a: Optional[float] = None,
        gamma_b: Optional[float] = None, r0: str = "mid", free_cap: str = "basal",
        k_ico: str = "in-bending", formulas: str = "corrected", bndry_faces: str = "n",
        cap_tol: float = 1e-14, on_unconverged: str = "warn") -> Result: ...
def screened(*, n: int = 5, gamma: float = 0.9, gamma_a: Optional[float] = None,
             gamma_b: Optional[float] = None, gamma_defect: Optional[float] = None,
             rbg_over_h: float = 5.0, line_tension: float = 0.0, r0: str = "mid",
             free_cap: str = "basal", k_ico: str = "in-bending", formulas: str = "corrected",
             bndry_faces: str = "n", cap_tol: float = 1e-14,
             on_unconverged: str = "warn") -> Result: ...
def critical(n: int = 5, gamma: float = 0.9,
             rbg_over_h: Union[float, Sequence[float], npt.NDArray[np.float64]] = 5.0, *,
             tol: float = 1e-6, gamma_a: Optional[float] = None, gamma_b: Optional[float] = None,
             r0: str = "mid", free_cap: str = "basal", k_ico: str = "in-bending",
             formulas: str = "corrected", bndry_faces: str = "n",
             cap_tol: float = 1e-14) -> Result: ...

class Landscape:
    report: Result
    half_angle_deg: npt.NDArray[np.float64]  # (nh,)
    a: npt.NDArray[np.float64]  # (na,)
    energy: np.ma.MaskedArray  # (nh, na) float64, masked where infeasible
    delta_e: Optional[np.ma.MaskedArray]  # (nh, na); None for the core scene
    feasible: npt.NDArray[np.bool_]  # (nh, na)
    reference_energy: Optional[float]
    def to_frame(self) -> Any: ...

def landscape(scene: str = "tip", *, gamma: float = 0.9, n: int = 5,
              half_angle_deg: Optional[npt.ArrayLike] = None, a: Optional[npt.ArrayLike] = None,
              grid: tuple = (201, 201), gamma_a: Optional[float] = None,
              gamma_b: Optional[float] = None, gamma_defect: Optional[float] = None,
              rbg_over_h: float = 5.0, line_tension: float = 0.0, r0: str = "mid",
              free_cap: str = "basal", k_ico: str = "in-bending", formulas: str = "corrected",
              bndry_faces: str = "n", cap_tol: float = 1e-14, force: bool = False,
              as_frame: bool = False) -> Any: ...

class Shell:
    label: str
    @classmethod
    def caspar_klug(cls, t1: int, t2: int = 0) -> Shell: ...
    @classmethod
    def random(cls, n: int, seed: int = 1) -> Shell: ...
    @classmethod
    def from_fe(cls, path: Any) -> Shell: ...
    @classmethod
    def from_vtp(cls, path: Any) -> Shell: ...
    @classmethod
    def from_json(cls, path: Any) -> Shell: ...

class ShellReport:
    result: Result
    vertices: npt.NDArray[np.float64]  # (N, 3)
    triangles: npt.NDArray[np.int64]  # (T, 3)
    cell_id: npt.NDArray[np.int64]  # (T,), -1: none
    face_type: npt.NDArray[np.int64]  # (T,), 0 apical, 1 basal, 2 lateral
    @property
    def energy(self) -> float: ...
    @property
    def converged(self) -> bool: ...
    @property
    def termination(self) -> str: ...
    @property
    def levels(self) -> list: ...
    @property
    def cells(self) -> Any: ...
    def write_vtp(self, path: Any) -> None: ...
    def write_fe(self, path: Any) -> None: ...

def relax_options() -> tuple: ...
def relax(shell: Shell, model: str = "vm", *, checkpoint: Any = None, resume: bool = False,
          checkpoint_every: float = 30.0,
          progress: Optional[Callable[[int, int, float, float], Any]] = None,
          progress_every: int = 100, on_unconverged: str = "warn",
          **options: Any) -> ShellReport: ...
def write_vtp(report: ShellReport, path: Any) -> None: ...
def write_fe(report: ShellReport, path: Any) -> None: ...
