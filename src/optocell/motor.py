"""Motor-stress orientation fields (Section 7, Eqs. 29-31).

The active stress is σ_m(x, t) = (σ_bck + σ_act(x, t)) · N(x) (2D tension after × h_c), where
N(x) is a dimensionless orientation tensor: PA changes the strength, not the direction.

=============  ===================================================================
spec           N(x)
=============  ===================================================================
``isotropic``  the identity (the supplement's listing: ``active(σ, σ)``)
``x``          e_x ⊗ e_x
``y``          e_y ⊗ e_y  (Eq. 30, the disc-pattern default)
angle φ [deg]  n ⊗ n with n = (cos φ, sin φ), Eq. 29
``hazard``     Eq. 31: Ω1 → φ = 0°, Ω2 → φ = 60°, Ω3 → φ = -60° (see :mod:`optocell.patterns`)
``default``    the pattern's default (``y`` for disc and donut, ``hazard`` for hazard,
               ``isotropic`` for the polygon patterns and files)
``aic:A``      diag(1, (1 - A)/(1 + A)) with the anisotropy coefficient A in (-1, 1):
               σ_yy = σ_xx (1 - A)/(1 + A), so A > 0 is stronger along x, A = 0 is
               isotropic, A → 1 uniaxial along x, A → -1 along y (σ_back scales σ_xx)
``tensor:Nxx,Nyy,Nxy``  the symmetric tensor [[Nxx, Nxy], [Nxy, Nyy]]; it must be positive
               semi-definite (Nxx, Nyy ≥ 0, Nxx Nyy ≥ Nxy²), finite and not zero.
               ``tensor:1,0,0`` is ``x``, ``tensor:0,1,0`` is ``y``, ``tensor:1,1,0``
               isotropic; the tension σ h_c multiplies N, so U_s scales with N².
=============  ===================================================================

The photoactivated stress can have its own orientation (``pa_motor`` of
:func:`optocell.system.build_system`, ``--pa-motor``): the active load is then
T_bck(t) N_back + T_act(t) N_pa.

A :class:`MotorField` can also carry a pointwise tensor function (e.g. from an actin image,
``optocell.orientation``): ``tensor_func(xy) -> (2, 2, n)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Optional, Union

import numpy as np

from .errors import InputError
from .shapes import Pattern

__all__ = ["uniaxial", "ISOTROPIC", "HAZARD_ANGLES_DEG", "MotorField", "AIC_MIN", "aic", "check_tensor",
           "tensor_label", "motor_field", "tensor_summary", "same_tensors", "check_motor_text"]


def uniaxial(phi_deg: float) -> np.ndarray:
    """Eq. 29 orientation tensor n⊗n for fibres at angle φ from the x axis."""
    p = math.radians(phi_deg)
    c, s = math.cos(p), math.sin(p)
    return np.array([[c * c, c * s], [c * s, s * s]])


ISOTROPIC = np.eye(2)
HAZARD_ANGLES_DEG = {"Omega1": 0.0, "Omega2": 60.0, "Omega3": -60.0}


@dataclass(frozen=True, eq=False)
class MotorField:
    """Orientation tensor field N(x): per motor region of the pattern, or pointwise.

    Two motor fields are equal (and hash alike) when their :meth:`key` is equal: the key is the
    content (the region tensors, or the ``content_key`` of a pointwise field), never the
    identity of the object, so caches of operators and systems are shared between equal fields.

    A pointwise field (``tensor_func``) needs a ``content_key``: a string that changes whenever
    the function's values change (its builder computes it, e.g. a hash of the image and the
    parameters). If not given, ``tensor_func.content_key()`` is used when the function has one
    (:class:`optocell.orientation.OrientationField` does).

    Examples
    --------
    >>> from optocell import MotorField
    >>> MotorField("isotropic", region_tensors=(((1.0, 0.0), (0.0, 1.0)),)).label
    'isotropic'
    """

    label: str
    region_tensors: Optional[tuple] = None  # one 2x2 tuple per pattern motor region
    tensor_func: Optional[Callable[[np.ndarray], np.ndarray]] = None
    content_key: Optional[str] = None

    def __post_init__(self):
        if (self.region_tensors is None) == (self.tensor_func is None):
            raise ValueError("MotorField needs exactly one of region_tensors or tensor_func")
        if self.tensor_func is not None and self.content_key is None:
            own = getattr(self.tensor_func, "content_key", None)
            if not callable(own):
                raise InputError("motor: a pointwise motor field (tensor_func) needs content_key, a string identifying "
                                 "its values (e.g. a hash of the image and parameters it was built from)")
            object.__setattr__(self, "content_key", str(own()))
        if self.region_tensors is not None:
            T = np.asarray(self.region_tensors, dtype=float)
            if T.ndim != 3 or T.shape[1:] != (2, 2) or not np.all(np.isfinite(T)):
                raise InputError(f"motor: region tensors must be finite 2x2 tensors, got shape {T.shape}")
            object.__setattr__(self, "region_tensors", tuple(tuple(tuple(float(x) for x in row) for row in t) for t in T))

    def tensors_at(self, xy: np.ndarray, region: np.ndarray) -> np.ndarray:
        """N at points ``xy`` (2, n) with motor-region indices ``region`` (n,) → (2, 2, n)."""
        if self.tensor_func is not None:
            N = np.asarray(self.tensor_func(xy), dtype=float)
            if N.shape != (2, 2, xy.shape[1]):
                raise InputError(f"motor: tensor function returned shape {N.shape}, expected (2, 2, {xy.shape[1]})")
            return N
        T = np.asarray(self.region_tensors, dtype=float)  # (R, 2, 2)
        return np.moveaxis(T[region], 0, -1)

    def key(self) -> str:
        """Content key: the label (it is reported) and the tensors or the pointwise field's content_key."""
        if self.tensor_func is not None:
            return f"{self.label}:func:{self.content_key}"
        return f"{self.label}:{np.round(np.asarray(self.region_tensors), 15).tolist()}"

    def __eq__(self, other) -> bool:
        if not isinstance(other, MotorField):
            return NotImplemented
        return self.key() == other.key()

    def __hash__(self) -> int:
        return hash(self.key())


#: the trusted range of a motor tensor's largest entry (dimensionless weights of σ; isotropic
#: and the uniaxial tensors have 1): beyond it σ·N leaves the stress range (tensor:1e150,1e150,0
#: gave U_s 3.3e299 pJ; tensor:0,0,1e-300 passed an underflowed determinant)
TENSOR_MIN, TENSOR_MAX = 1e-6, 1e3
#: aic:A with (1 - A)/(1 + A) = TENSOR_MAX
AIC_MIN = (1.0 - TENSOR_MAX) / (1.0 + TENSOR_MAX)


def aic(A: float, field: str = "motor") -> np.ndarray:
    """Anisotropy-coefficient tensor diag(1, (1 - A)/(1 + A)) for A in (-1, 1) (module table).

    Examples
    --------
    >>> from optocell import aic
    >>> aic(0.5).round(4).tolist()
    [[1.0, 0.0], [0.0, 0.3333]]
    """
    try:
        a = float(A)
    except (TypeError, ValueError):
        raise InputError(f"{field}: aic:A expects a number A in (-1, 1), got {A!r}") from None
    if not (-1.0 < a < 1.0):
        raise InputError(f"{field}: aic:A needs A in (-1, 1) (σ_yy/σ_xx = (1 - A)/(1 + A)), got {A!r}")
    if (1.0 - a) / (1.0 + a) > TENSOR_MAX:  # A → -1: σ_yy without bound (aic:-0.999999999: σ_yy 8e9 kPa)
        raise InputError(f"{field}: aic:A needs A in ({AIC_MIN:.6g}, 1) (σ_yy/σ_xx = (1 - A)/(1 + A) at most "
                         f"{TENSOR_MAX:g}, the stress range), got {A!r}")
    return np.diag([1.0, (1.0 - a) / (1.0 + a)])


def check_tensor(N, field: str = "motor") -> np.ndarray:
    """Validate a 2x2 orientation tensor: finite, symmetric, positive semi-definite, not zero.

    Examples
    --------
    >>> from optocell import check_tensor
    >>> check_tensor([[1.0, 0.0], [0.0, 0.5]]).tolist()
    [[1.0, 0.0], [0.0, 0.5]]
    """
    try:
        T = np.asarray(N, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{field}: tensor must be numbers, got {N!r}") from None
    if T.shape != (2, 2):
        raise InputError(f"{field}: tensor must be 2x2 (tensor:Nxx,Nyy,Nxy), got shape {T.shape}")
    if not np.all(np.isfinite(T)):
        raise InputError(f"{field}: tensor entries must be finite, got {T.tolist()}")
    scale = float(np.max(np.abs(T)))
    if abs(T[0, 1] - T[1, 0]) > 1e-12 * max(scale, 1.0):
        raise InputError(f"{field}: tensor must be symmetric, got {T.tolist()}")
    if scale == 0.0:
        raise InputError(f"{field}: tensor is zero (no motor stress); give a non-zero tensor")
    if not TENSOR_MIN <= scale <= TENSOR_MAX:
        raise InputError(f"{field}: tensor entries: the largest |N| must lie in [{TENSOR_MIN:g}, {TENSOR_MAX:g}] "
                         f"(dimensionless weights of σ; isotropic = 1), got {scale:.4g}")
    S = 0.5 * (T + T.T) / scale  # scaled: no under- or overflow in the test below
    if S[0, 0] < -1e-12 or S[1, 1] < -1e-12 or np.linalg.eigvalsh(S)[0] < -1e-12:
        ev = np.linalg.eigvalsh(0.5 * (T + T.T))
        raise InputError(f"{field}: tensor must be positive semi-definite (Nxx, Nyy ≥ 0 and Nxx·Nyy ≥ Nxy²), "
                         f"got eigenvalues {ev[0]:.4g}, {ev[1]:.4g}")
    return 0.5 * (T + T.T)


def _parse_tensor(text: str, field: str) -> np.ndarray:
    parts = [q.strip() for q in text.split(",")]
    try:
        if len(parts) != 3:
            raise ValueError
        nxx, nyy, nxy = (float(q) for q in parts)
    except ValueError:
        raise InputError(f"{field}: tensor:Nxx,Nyy,Nxy expects three numbers, got {'tensor:' + text!r}") from None
    return check_tensor([[nxx, nxy], [nxy, nyy]], field)


def _fmt(x: float) -> str:
    return f"{x:.6g}"


def tensor_label(T: np.ndarray) -> str:
    """``tensor:Nxx,Nyy,Nxy`` spec of a constant tensor (round-trips through :func:`motor_field`)."""
    return f"tensor:{_fmt(T[0, 0])},{_fmt(T[1, 1])},{_fmt(T[0, 1])}"


def motor_field(spec: Union[str, float, int, np.ndarray, MotorField, None], pattern: Pattern, field: str = "motor") -> MotorField:
    """Build the motor field for ``spec`` (see module table) on ``pattern``.

    ``spec`` may also be a 2x2 array (a constant tensor, checked like ``tensor:``) or a
    ready :class:`MotorField` (returned as is). ``field`` names the option in error messages.

    Parameters
    ----------
    spec : str, float, array or MotorField
        ``isotropic``, ``x``, ``y``, ``hazard``, ``default``, ``aic:A``, ``tensor:Nxx,Nyy,Nxy``,
        an angle in degrees, a 2x2 tensor, or a ready :class:`MotorField`.
    pattern : Pattern
        The pattern whose motor regions the field covers.
    field : str
        The option named in error messages.

    Returns
    -------
    MotorField

    Examples
    --------
    >>> from optocell import disc, motor_field
    >>> motor_field("default", disc(1000.0)).label  # the disc's default, Eq. 30
    'y'
    """
    if isinstance(spec, MotorField):
        return spec
    if spec is None or (isinstance(spec, str) and spec.strip().lower() == "default"):
        spec = pattern.default_motor
    nreg = len(pattern.motor_regions)
    if isinstance(spec, (np.ndarray, list, tuple)):
        T = check_tensor(spec, field)
        return MotorField(tensor_label(T), tuple([T.tolist()] * nreg))
    if isinstance(spec, (int, float)) and not isinstance(spec, bool):
        if not math.isfinite(float(spec)):
            raise InputError(f"{field}: angle must be finite, got {spec!r}")
        T = uniaxial(float(spec))
        return MotorField(f"uniaxial {float(spec):g} deg", tuple([T.tolist()] * nreg))
    return _named_motor(str(spec).strip().lower(), spec, pattern, field)


def _named_motor(s: str, spec, pattern: Pattern, field: str) -> MotorField:
    """The motor field of a name (``isotropic``, ``x``, ``y``, ``hazard``, ``aic:A``,
    ``tensor:...``) or of an angle written as text."""
    nreg = len(pattern.motor_regions)
    if s == "isotropic":
        return MotorField("isotropic", tuple([ISOTROPIC.tolist()] * nreg))
    if s == "x":
        return MotorField("x", tuple([[[1.0, 0.0], [0.0, 0.0]]] * nreg))
    if s == "y":  # exactly e_y ⊗ e_y (uniaxial(90) has cos 90° ≈ 6e-17 off the diagonal)
        return MotorField("y", tuple([[[0.0, 0.0], [0.0, 1.0]]] * nreg))
    if s == "hazard":
        if pattern.kind != "hazard":
            raise InputError(f"{field}: 'hazard' (Eq. 31) needs the hazard pattern")
        return MotorField("hazard (Eq. 31)", tuple(uniaxial(HAZARD_ANGLES_DEG[n]).tolist() for n in pattern.motor_regions))
    if s.startswith("aic:"):
        T = aic(s[4:].strip(), field)
        return MotorField(f"aic:{_fmt(float(s[4:]))}", tuple([T.tolist()] * nreg))
    if s.startswith("tensor:"):
        T = _parse_tensor(s[7:], field)
        return MotorField(tensor_label(T), tuple([T.tolist()] * nreg))
    try:
        phi = float(s)
    except ValueError:
        raise InputError(f"{field}: must be isotropic, x, y, default, hazard, aic:A, tensor:Nxx,Nyy,Nxy "
                         f"or an angle in degrees, got {spec!r}") from None
    return motor_field(phi, pattern, field)


def tensor_summary(motor: MotorField):
    """The constant tensor [[Nxx, Nxy], [Nxy, Nyy]] of ``motor`` (one per region if they differ;
    None for a pointwise field) — what results record."""
    if motor.region_tensors is None:
        return None
    T = [np.asarray(t, float).tolist() for t in motor.region_tensors]
    return T[0] if all(np.array_equal(T[0], t) for t in T) else T


def same_tensors(a: MotorField, b: MotorField) -> bool:
    """True when two fields give the same N everywhere (same region tensors, or the same key)."""
    if a.region_tensors is not None and b.region_tensors is not None:
        return np.array_equal(np.asarray(a.region_tensors, float), np.asarray(b.region_tensors, float))
    return a.key() == b.key()


def check_motor_text(text: str, field: str = "motor") -> None:
    """Validate the numbers of an ``aic:A`` or ``tensor:Nxx,Nyy,Nxy`` spec (raises InputError)."""
    s = str(text).strip().lower()
    if s.startswith("aic:"):
        aic(s[4:].strip(), field)
    elif s.startswith("tensor:"):
        _parse_tensor(s[7:], field)
