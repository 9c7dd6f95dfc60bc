"""The swimmer: mobility blocks and magnetisation, loading, validation and units.

Conventions (the paper's, section 2):

* Body frame. All blocks are constant in the body frame; the magnetisation ``m`` is a unit
  vector in that frame.
* Mobility. ``[v; omega] = M [f; tau]`` with ``M = [[M11, M12], [M12^T, M22]]``; with no force
  and the magnetic torque ``tau = m x B`` this gives ``v = M12 (m x B)``, ``omega = M22 (m x B)``.
* Drag input. From drag blocks ``D = [[D11, D12], [D12^T, D22]]`` the mobility is
  ``M = (D^-1 + D^-T)/2``, exactly as the paper does for its slightly asymmetric data.
* Scaling. Lengths by ``l``, time by ``t_c = eta l^3 / (m B)``, so the Mason number is
  ``Ma = alpha t_c`` and velocities are in units ``m B / (eta l^2)``; drag blocks are in units
  ``eta l``, ``eta l^2``, ``eta l^3`` and mobility blocks in the inverse units.
"""

from __future__ import annotations

import dataclasses
import math
import sys
import warnings
from collections.abc import Mapping
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from . import problems
from .errors import AsymmetryWarning, InputError
from .files import atomic_write_text, read_text
from .linalg import unit
from .tomlio import dumps
from .tomlio import loads as toml_loads
from .units import parse_quantity

__all__ = [
    "Swimmer",
    "Physical",
    "Scaling",
    "load_swimmer",
    "swimmer_names",
    "SYMMETRY_ROUNDOFF",
    "SYMMETRY_TOLERANCE",
    "PHYSICAL_RANGE",
]

#: Relative asymmetry ``|X - X^T| / |X|`` (max norms) below which a matrix is taken as
#: symmetric up to round-off and symmetrised silently.
SYMMETRY_ROUNDOFF = 1e-10
#: Relative asymmetry up to which a matrix is symmetrised with an :class:`AsymmetryWarning`
#: (silently if the swimmer file says ``symmetrise = true``); beyond it the input is rejected.
SYMMETRY_TOLERANCE = 1e-2

_BLOCK_NAMES_DRAG = ("D11", "D12", "D22")
_BLOCK_NAMES_MOB = ("M11", "M12", "M22")


def _has_bool(value) -> bool:
    if isinstance(value, (bool, np.bool_)):
        return True
    if isinstance(value, (list, tuple)):
        return any(_has_bool(v) for v in value)
    return False


def _numbers(value: Any, what: str, kind: str) -> np.ndarray:
    """``value`` as a float array; booleans (TOML ``true`` would read as 1.0), text and
    integers beyond the float range are refused with one line."""
    if _has_bool(value):
        raise InputError(f"{what} must be {kind} of numbers, not true/false")
    try:
        return np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{what} must be {kind} of numbers") from None
    except OverflowError:
        raise InputError(f"{what} has a number too large for a float (beyond 1.8e308)") \
            from None


def _matrix(value: Any, what: str) -> np.ndarray:
    a = _numbers(value, what, "a 3x3 array")
    if a.shape != (3, 3):
        raise InputError(f"{what} must be 3x3, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise InputError(f"{what} has non-finite entries")
    size = float(np.max(np.abs(a)))
    if size != 0.0 and not 1e-100 <= size <= 1e100:
        raise InputError(f"{what} has entries of size {size:.3g}: the blocks are "
                         "non-dimensional (units eta l^k, of order 1); rescale them")
    return a


def _unit_vector(value: Any, what: str) -> np.ndarray:
    a = _numbers(value, what, "3").reshape(-1)
    if a.shape != (3,):
        raise InputError(f"{what} must have 3 components, got {a.size}")
    if not np.all(np.isfinite(a)):
        raise InputError(f"{what} has non-finite components")
    if float(np.max(np.abs(a))) < 1e-300:
        raise InputError(f"{what} is zero; a direction is needed")
    return unit(a, what)  # overflow-safe: (1e200, 1e200, 0) is (1, 1, 0)/sqrt 2


def _asymmetry(a: np.ndarray) -> float:
    scale = float(np.max(np.abs(a)))
    return 0.0 if scale == 0.0 else float(np.max(np.abs(a - a.T))) / scale


def _check_symmetric(a: np.ndarray, what: str, *, quiet: bool) -> None:
    asym = _asymmetry(a)
    if asym > SYMMETRY_TOLERANCE:
        raise InputError(
            f"{what} is not symmetric (relative asymmetry {asym:.2e} > {SYMMETRY_TOLERANCE:g})"
        )
    if asym > SYMMETRY_ROUNDOFF and not quiet:
        warnings.warn(
            f"{what} is asymmetric by {asym:.2e} (relative); symmetrised",
            AsymmetryWarning,
            stacklevel=4,
        )


def _check_positive_definite(a: np.ndarray, what: str) -> None:
    ev = np.linalg.eigvalsh((a + a.T) / 2)
    if ev[0] <= 1e-14 * max(abs(ev[-1]), 1e-300):
        raise InputError(f"{what} is not positive definite (smallest eigenvalue {ev[0]:.3e})")


#: Dynamic viscosity of water at 20 °C and 0.101325 MPa [Pa s]: 1001.6 µPa s from the IAPWS 2008
#: formulation (Huber et al., J. Phys. Chem. Ref. Data 38, 101 (2009), table of recommended
#: values).
WATER_VISCOSITY_20C = 1.0016e-3

_PHYSICAL_SCALARS = {  # key -> (dimension for unit strings, required)
    "length": ("length", True),
    "moment": ("moment", True),
    "viscosity": ("viscosity", False),
    "density": ("density", False),
    "fluid_density": ("density", False),
    "temperature": ("temperature", False),
    "volume": ("volume", False),
}
_PHYSICAL_VECTORS = ("centre_of_mass", "centre_of_volume")
#: Range of every ``[physical]`` scalar in SI: far beyond any swimmer, fluid or bench (a
#: length of 1e-50 m to 1e50 m), and narrow enough that the products of the scalings (``eta
#: l^3``, ``rho_f V l g``: at most four factors) can neither overflow nor underflow.
PHYSICAL_RANGE = (1e-50, 1e50)


@dataclasses.dataclass(frozen=True, kw_only=True)
class Physical:
    """Physical (SI) data of a swimmer: the ``[physical]`` table of a swimmer file.

    The non-dimensional model needs none of it; these numbers turn its results into lab
    units through :class:`Scaling` (``t_c = eta l^3 / (|m| B)``, velocity unit
    ``|m| B / (eta l^2)``).

    Attributes
    ----------
    length : float
        The length ``l`` of the scaling [m] (the unit of length of the mobility blocks).
    moment : float
        Magnitude ``|m|`` of the magnetic moment [A m^2].
    viscosity : float
        Dynamic viscosity ``eta`` of the fluid [Pa s]; default :data:`WATER_VISCOSITY_20C`
        (water at 20 °C, IAPWS 2008: 1.0016 mPa s).
    density, fluid_density : float or None
        Density of the swimmer and of the fluid [kg/m^3] (for gravity and buoyancy).
    temperature : float or None
        Temperature [K] (for thermal noise).
    volume : float or None
        Volume of the body [m^3] (``hydro`` writes it from the geometry).
    centre_of_mass, centre_of_volume : tuple of 3 floats or None
        Body-frame positions in units of ``l`` relative to the mobility's reference point
        (the centre of volume defaults to the reference point).

    Values are validated on construction: positive and finite (the centres: 3 finite
    numbers); a violation raises :class:`InputError` with one line.

    Examples
    --------
    A 20 µm swimmer with a moment of 1e-12 A m^2 in water, driven by 5 mT at 20 Hz:

    >>> p = Physical(length=20e-6, moment=1e-12)
    >>> p.viscosity
    0.0010016
    >>> round(p.mason(5e-3, 20.0), 4)
    0.2014
    >>> round(p.frequency(5e-3, p.mason(5e-3, 20.0)), 6)
    20.0
    """

    length: float
    moment: float
    viscosity: float = WATER_VISCOSITY_20C
    density: float | None = None
    fluid_density: float | None = None
    temperature: float | None = None
    volume: float | None = None
    centre_of_mass: tuple[float, float, float] | None = None
    centre_of_volume: tuple[float, float, float] | None = None

    def __post_init__(self):
        for key, (_, required) in _PHYSICAL_SCALARS.items():
            v = getattr(self, key)
            if v is None and not required:
                continue
            if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
                raise InputError(f"[physical] {key} must be a number, got {v!r}")
            try:
                v = float(v)
            except OverflowError:  # an int beyond the float range
                v = math.inf
            if not (math.isfinite(v) and v > 0):
                raise InputError(f"[physical] {key} must be positive and finite, got {v!r}")
            lo, hi = PHYSICAL_RANGE
            if not lo <= v <= hi:
                raise InputError(f"[physical] {key} must lie in [{lo:g}, {hi:g}] (SI) for the "
                                 f"scalings to stay finite, got {v:g}")
            object.__setattr__(self, key, v)
        for key in _PHYSICAL_VECTORS:
            v = getattr(self, key)
            if v is None:
                continue
            try:
                a = np.array(v, dtype=float).reshape(-1)
            except (TypeError, ValueError):
                raise InputError(f"[physical] {key} must be 3 numbers") from None
            if a.shape != (3,) or not np.all(np.isfinite(a)):
                raise InputError(f"[physical] {key} must be 3 finite numbers, got {v!r}")
            object.__setattr__(self, key, tuple(float(x) for x in a))

    @classmethod
    def from_dict(cls, table: Mapping[str, Any]) -> Physical:
        """From a ``[physical]`` table: numbers in SI or unit strings (``length = "20um"``)."""
        if not isinstance(table, Mapping):
            raise InputError("[physical] must be a table")
        unknown = set(table) - set(_PHYSICAL_SCALARS) - set(_PHYSICAL_VECTORS)
        if unknown:
            raise InputError(f"[physical] has unknown key(s) {', '.join(sorted(unknown))}")
        missing = [k for k, (_, req) in _PHYSICAL_SCALARS.items() if req and k not in table]
        if missing:
            raise InputError(f"[physical] lacks {', '.join(missing)}")
        values: dict[str, Any] = {}
        for key, value in table.items():
            if key in _PHYSICAL_SCALARS and isinstance(value, str):
                try:
                    value = parse_quantity(value, _PHYSICAL_SCALARS[key][0])
                except InputError as exc:
                    raise InputError(f"[physical] {key}: {exc}") from None
            values[key] = value
        return cls(**values)

    def to_dict(self) -> dict[str, Any]:
        """The ``[physical]`` table (SI floats; ``None`` entries left out), lossless."""
        out: dict[str, Any] = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if v is not None:
                out[f.name] = list(v) if isinstance(v, tuple) else v
        return out

    def scaling(self, field: float) -> Scaling:
        """The :class:`Scaling` at field magnitude ``field`` [T]."""
        return Scaling(self.length, self.viscosity, self.moment, float(field))

    def mason(self, field: float, frequency: float) -> float:
        """Mason number ``Ma = 2 pi f eta l^3 / (|m| B)`` of a field of magnitude ``field`` [T]
        rotating at ``frequency`` [Hz]."""
        return float(self.scaling(field).mason(2 * math.pi * float(frequency)))

    def frequency(self, field: float, mason: float) -> float:
        """Rotation frequency [Hz] of the field for Mason number ``mason`` at ``field`` [T]."""
        return float(self.scaling(field).angular_velocity(mason)) / (2 * math.pi)


@dataclasses.dataclass(frozen=True, eq=False)
class Swimmer:
    """A rigid magnetic swimmer: non-dimensional mobility blocks and unit magnetisation.

    Build one with :meth:`from_drag`, :meth:`from_mobility` or :func:`load_swimmer`; the
    constructor expects already validated data.

    Attributes
    ----------
    name, source : str
        Identification and provenance of the data.
    M12, M22 : ndarray (3, 3)
        Coupling and rotational mobility blocks (body frame, non-dimensional); ``M22`` is
        symmetric positive definite.
    M11 : ndarray (3, 3) or None
        Translational block, if known (it does not enter the equilibria).
    magnetisation : ndarray (3,)
        Unit magnetic moment direction ``m`` in the body frame.
    magnetisations : mapping
        Named alternative magnetisations (unit vectors) shipped with the data.
    drag : tuple of ndarray or None
        The drag blocks ``(D11, D12, D22)`` as given, if the swimmer was built from drag.
    metadata : mapping
        Other tables of the file (``geometry``, ``scales``, ...), kept for reference.
    physical : Physical or None
        Physical (SI) data from the optional ``[physical]`` table: length, moment, viscosity,
        ... (see :class:`Physical`); ``None`` for a purely non-dimensional swimmer.

    Examples
    --------
    >>> sw = load_swimmer("A")
    >>> sw
    Swimmer(name='A', magnetisation=[0.6755, -0.7369, 0.0245])
    >>> sw.M22.shape
    (3, 3)

    A toy swimmer from its mobility blocks (the magnetisation is normalised):

    >>> import numpy as np
    >>> toy = Swimmer.from_mobility(np.zeros((3, 3)), np.eye(3), [1, 1, 0], name="toy")
    >>> toy
    Swimmer(name='toy', magnetisation=[0.7071, 0.7071, 0.0000])
    >>> toy.with_magnetisation([0, 0, 2]).magnetisation.tolist()
    [0.0, 0.0, 1.0]
    """

    name: str
    source: str
    M12: np.ndarray
    M22: np.ndarray
    magnetisation: np.ndarray
    M11: np.ndarray | None = None
    magnetisations: Mapping[str, np.ndarray] = dataclasses.field(
        default_factory=lambda: MappingProxyType({})
    )
    drag: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
    metadata: Mapping[str, Any] = dataclasses.field(default_factory=lambda: MappingProxyType({}))
    physical: Physical | None = None

    def __post_init__(self):
        if self.physical is not None and not isinstance(self.physical, Physical):
            raise InputError("Swimmer.physical must be a Physical or None")
        for field in ("M12", "M22", "magnetisation", "M11"):
            v = getattr(self, field)
            if v is not None:
                v = np.array(v, dtype=float)
                v.flags.writeable = False
                object.__setattr__(self, field, v)

    # -- constructors -------------------------------------------------------------------
    @classmethod
    def from_drag(cls, D11: ArrayLike, D12: ArrayLike, D22: ArrayLike, magnetisation: ArrayLike,
                  *, name: str = "swimmer", source: str = "", symmetrise: bool = False,
                  magnetisations: Mapping[str, ArrayLike] | None = None,
                  metadata: Mapping[str, Any] | None = None) -> Swimmer:
        """Swimmer from non-dimensional drag blocks; ``M = (D^-1 + D^-T)/2``.

        ``D11`` and ``D22`` must be symmetric up to :data:`SYMMETRY_TOLERANCE` (an
        :class:`AsymmetryWarning` is issued above round-off unless ``symmetrise`` is true) and
        the symmetrised 6x6 drag matrix positive definite.

        Parameters
        ----------
        D11, D12, D22 : array_like (3, 3)
            Non-dimensional drag blocks (units ``eta l``, ``eta l^2``, ``eta l^3``).
        magnetisation : array_like (3,)
            Magnetic moment direction in the body frame (normalised here).
        name, source : str
            Identification and provenance.
        symmetrise : bool
            Symmetrise ``D11`` and ``D22`` silently (no :class:`AsymmetryWarning`).
        magnetisations : mapping of str to array_like, optional
            Named alternative magnetisations.
        metadata : mapping, optional
            Other tables to keep (``geometry``, ``scales``, ...).

        Returns
        -------
        Swimmer

        Examples
        --------
        A sphere of radius 1/2 (``D11 = 3 pi``, ``D22 = pi``, no coupling):

        >>> import numpy as np
        >>> sw = Swimmer.from_drag(3 * np.pi * np.eye(3), np.zeros((3, 3)), np.pi * np.eye(3),
        ...                        [0, 0, 1], name="sphere")
        >>> round(float(sw.M22[0, 0] * np.pi), 12)
        1.0
        """
        D11 = _matrix(D11, "D11")
        D12 = _matrix(D12, "D12")
        D22 = _matrix(D22, "D22")
        _check_symmetric(D11, "D11", quiet=symmetrise)
        _check_symmetric(D22, "D22", quiet=symmetrise)
        D = np.block([[D11, D12], [D12.T, D22]])
        _check_positive_definite(D, "the drag matrix D")
        Dinv = np.linalg.inv(D)
        M = (Dinv + Dinv.T) / 2
        return cls._build(M[:3, :3], M[:3, 3:], M[3:, 3:], magnetisation, name=name,
                          source=source, magnetisations=magnetisations, metadata=metadata,
                          drag=(D11, D12, D22))

    @classmethod
    def from_mobility(cls, M12: ArrayLike, M22: ArrayLike, magnetisation: ArrayLike, *,
                      M11: ArrayLike | None = None, name: str = "swimmer", source: str = "",
                      symmetrise: bool = False,
                      magnetisations: Mapping[str, ArrayLike] | None = None,
                      metadata: Mapping[str, Any] | None = None) -> Swimmer:
        """Swimmer from non-dimensional mobility blocks (``M11`` optional).

        Parameters
        ----------
        M12, M22 : array_like (3, 3)
            Coupling and rotational mobility blocks; ``M22`` symmetric positive definite.
        magnetisation : array_like (3,)
            Magnetic moment direction in the body frame (normalised here).
        M11 : array_like (3, 3), optional
            Translational block; if given the whole 6x6 mobility must be positive definite.
        name, source, symmetrise, magnetisations, metadata
            As in :meth:`from_drag`.

        Returns
        -------
        Swimmer

        Examples
        --------
        >>> import numpy as np
        >>> Swimmer.from_mobility(np.zeros((3, 3)), np.eye(3), [0, 3, 4]).magnetisation.tolist()
        [0.0, 0.6, 0.8]
        """
        M12 = _matrix(M12, "M12")
        M22 = _matrix(M22, "M22")
        _check_symmetric(M22, "M22", quiet=symmetrise)
        M22 = (M22 + M22.T) / 2
        _check_positive_definite(M22, "the rotational mobility M22")
        if M11 is not None:
            M11 = _matrix(M11, "M11")
            _check_symmetric(M11, "M11", quiet=symmetrise)
            M11 = (M11 + M11.T) / 2
            _check_positive_definite(np.block([[M11, M12], [M12.T, M22]]), "the mobility matrix M")
        return cls._build(M11, M12, M22, magnetisation, name=name, source=source,
                          magnetisations=magnetisations, metadata=metadata, drag=None)

    @classmethod
    def _build(cls, M11, M12, M22, magnetisation, *, name, source, magnetisations, metadata,
               drag):
        m = _unit_vector(magnetisation, "the magnetisation")
        alts = {}
        for key, vec in (magnetisations or {}).items():
            alts[str(key)] = _unit_vector(vec, f"magnetisation {key!r}")
        return cls(name=str(name), source=str(source), M11=M11, M12=M12, M22=M22,
                   magnetisation=m, magnetisations=MappingProxyType(alts), drag=drag,
                   metadata=MappingProxyType(dict(metadata or {})))

    # -- derived ------------------------------------------------------------------------
    def with_magnetisation(self, magnetisation: ArrayLike | str) -> Swimmer:
        """The same body with another magnetisation: a vector, or the name of an alternative."""
        if isinstance(magnetisation, str):
            if magnetisation not in self.magnetisations:
                known = ", ".join(self.magnetisations) or "none"
                raise InputError(
                    f"swimmer {self.name!r} has no magnetisation named {magnetisation!r} "
                    f"(known: {known})"
                )
            m = self.magnetisations[magnetisation]
        else:
            m = _unit_vector(magnetisation, "the magnetisation")
        return dataclasses.replace(self, magnetisation=m)

    def with_physical(self, physical: Physical | None) -> Swimmer:
        """The same swimmer with the physical data ``physical`` (``None`` removes them)."""
        if physical is not None and not isinstance(physical, Physical):
            raise InputError("with_physical needs a Physical (or None)")
        return dataclasses.replace(self, physical=physical)

    @property
    def P(self) -> np.ndarray:
        """``P = M22 [m]x``: body angular velocity per unit field, ``omega = P B``."""
        m = self.magnetisation
        hat = np.array([[0.0, -m[2], m[1]], [m[2], 0.0, -m[0]], [-m[1], m[0], 0.0]])
        return self.M22 @ hat

    @property
    def chirality(self) -> np.ndarray:
        """Chirality matrix ``Ch = M12 M22^-1`` (paper section 3.4): ``v = Ch omega``."""
        return self.M12 @ np.linalg.inv(self.M22)

    def __repr__(self):
        m = ", ".join(f"{x:.4f}" for x in self.magnetisation)
        return f"Swimmer(name={self.name!r}, magnetisation=[{m}])"

    def to_toml(self) -> str:
        """The swimmer as a TOML file (the format of ``problems/swimmers``), lossless: floats
        are written with ``repr``. Drag-built swimmers keep their ``[drag]`` blocks."""
        data: dict[str, Any] = {"name": self.name, "source": self.source,
                                "magnetisation": self.magnetisation.tolist()}
        if self.drag is not None:
            data["symmetrise"] = True
        if self.magnetisations:
            data["magnetisations"] = {k: v.tolist() for k, v in self.magnetisations.items()}
        for key, value in self.metadata.items():
            data[key] = value
        if self.drag is not None:
            data["drag"] = {n: b.tolist() for n, b in zip(_BLOCK_NAMES_DRAG, self.drag)}
        else:
            blocks = {"M12": self.M12.tolist(), "M22": self.M22.tolist()}
            if self.M11 is not None:
                blocks["M11"] = self.M11.tolist()
            data["mobility"] = blocks
        if self.physical is not None:
            data["physical"] = self.physical.to_dict()
        return _dump_toml(data)

    def save(self, path: str | Path) -> Path:
        """Write :meth:`to_toml` to ``path`` atomically (see :mod:`symswim.files`: no partial
        file on failure, no planted symlink followed)."""
        return atomic_write_text(path, self.to_toml())


def _dump_toml(data: Mapping[str, Any]) -> str:
    return dumps(data)


def swimmer_names() -> list[str]:
    """Names of the swimmers shipped in ``problems/swimmers``.

    Returns
    -------
    list of str
        The names :func:`load_swimmer` accepts besides file paths, sorted.

    Examples
    --------
    >>> swimmer_names()
    ['A', 'B', 'meshkati2014', 'morozov2017-122.7', 'morozov2017-90']
    """
    return problems.swimmer_names()


def load_swimmer(spec: str | Path, *, magnetisation: ArrayLike | str | None = None) -> Swimmer:
    """Load a swimmer by shipped name (see :func:`swimmer_names`) or from a TOML file.

    Parameters
    ----------
    spec : str or Path
        A shipped name such as ``"A"`` or a path to a file in the format of
        ``problems/swimmers/A.toml``.
    magnetisation : sequence of 3 floats or str, optional
        Overrides the file's magnetisation (a vector, normalised, or a name from the file's
        ``[magnetisations]`` table).

    Returns
    -------
    Swimmer
        The validated swimmer (mobility from the file's ``[drag]`` or ``[mobility]`` table).

    Raises
    ------
    InputError
        Unknown name, unreadable or invalid file (one line naming the file and the problem).

    Examples
    --------
    >>> load_swimmer("A")
    Swimmer(name='A', magnetisation=[0.6755, -0.7369, 0.0245])
    >>> sw = load_swimmer("B", magnetisation="consistent")
    >>> sw.name, sorted(sw.magnetisations)
    ('B', ['consistent', 'listed', 'table'])
    """
    resource = problems.swimmer_file(str(spec))
    path = Path(spec)
    if resource is not None and path.exists():
        raise InputError(f"{str(spec)!r} is both a shipped swimmer and a file here: write "
                         f"./{str(spec)} for the file, or rename it")
    if resource is not None:
        text = resource.read_text(encoding="utf-8")
        where = f"shipped swimmer {spec!r}"
    else:
        if path.is_dir():
            raise InputError(f"{str(spec)!r} is a directory, not a swimmer file")
        if not path.is_file():
            names = ", ".join(problems.swimmer_names())
            raise InputError(f"no swimmer file {str(spec)!r} and no shipped swimmer of that name "
                             f"(shipped: {names})")
        text = read_text(path, note="; a swimmer file is TOML")
        where = str(path)
    data = toml_loads(text, where=where)
    sw = swimmer_from_dict(data, where=where)
    if magnetisation is not None:
        sw = sw.with_magnetisation(magnetisation)
    return sw


_KNOWN_KEYS = {"name", "source", "magnetisation", "magnetisations", "drag", "mobility",
               "symmetrise", "geometry", "scales", "hydro", "physical", "strain"}


def swimmer_from_dict(data: Mapping[str, Any], *, where: str = "swimmer data") -> Swimmer:
    """Swimmer from the parsed contents of a swimmer TOML file.

    Parameters
    ----------
    data : mapping
        The parsed TOML (``name``, ``magnetisation`` and one of ``[drag]`` or ``[mobility]``).
    where : str
        Name of the source, used in error messages.

    Returns
    -------
    Swimmer
    """
    unknown = set(data) - _KNOWN_KEYS
    if unknown:
        raise InputError(f"{where}: unknown key(s) {', '.join(sorted(unknown))}")
    if "magnetisation" not in data:
        raise InputError(f"{where}: missing 'magnetisation'")
    has_drag, has_mob = "drag" in data, "mobility" in data
    if has_drag == has_mob:
        raise InputError(f"{where}: give exactly one of the tables [drag] or [mobility]")
    symmetrise = data.get("symmetrise", False)
    if not isinstance(symmetrise, bool):
        raise InputError(f"{where}: 'symmetrise' must be true or false")
    common = dict(
        name=data.get("name", Path(where).stem),
        source=data.get("source", ""),
        symmetrise=symmetrise,
        magnetisations=data.get("magnetisations"),
        metadata={k: data[k] for k in ("geometry", "scales", "hydro", "strain") if k in data},
    )
    physical = None
    try:
        if "physical" in data:
            physical = Physical.from_dict(data["physical"])
        if has_drag:
            blocks = data["drag"]
            _require(blocks, _BLOCK_NAMES_DRAG, where, "drag")
            sw = Swimmer.from_drag(blocks["D11"], blocks["D12"], blocks["D22"],
                                   data["magnetisation"], **common)
        else:
            blocks = data["mobility"]
            _require(blocks, ("M12", "M22"), where, "mobility", optional=("M11",))
            sw = Swimmer.from_mobility(blocks["M12"], blocks["M22"], data["magnetisation"],
                                       M11=blocks.get("M11"), **common)
    except InputError as exc:
        raise InputError(f"{where}: {exc}") from None
    return sw if physical is None else sw.with_physical(physical)


def _require(table, names, where, what, optional=()):
    if not isinstance(table, Mapping):
        raise InputError(f"{where}: [{what}] must be a table")
    missing = [n for n in names if n not in table]
    if missing:
        raise InputError(f"{where}: [{what}] lacks {', '.join(missing)}")
    extra = set(table) - set(names) - set(optional)
    if extra:
        raise InputError(f"{where}: [{what}] has unknown key(s) {', '.join(sorted(extra))}")


@dataclasses.dataclass(frozen=True)
class Scaling:
    """Conversion between physical units (SI) and the paper's non-dimensional scaling.

    Parameters
    ----------
    length : float
        Characteristic length ``l`` [m].
    viscosity : float
        Dynamic viscosity ``eta`` [Pa s].
    moment : float
        Magnitude ``m`` of the magnetic moment [A m^2].
    field : float
        Magnitude ``B`` of the field [T].

    Examples
    --------
    >>> s = Scaling(length=20e-6, viscosity=1e-3, moment=1e-12, field=5e-3)
    >>> round(s.time, 6), round(s.velocity, 6)
    (0.0016, 0.0125)
    >>> round(float(s.mason(2 * 3.141592653589793 * 20)), 4)
    0.2011
    """

    length: float
    viscosity: float
    moment: float
    field: float

    def __post_init__(self):
        for name in ("length", "viscosity", "moment", "field"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise InputError(f"Scaling.{name} must be a positive finite number, got {v!r}")
        self._check_range()

    def _check_range(self):
        """Every product of the scalings a normal float: an overflow is an error, and so is a
        subnormal one (``|m| B`` below 2.2e-308 loses digits: ``--Ma=1e300`` at 20 Hz read
        back as 19.99999996 Hz)."""
        eta, ell, m, B = self.viscosity, self.length, self.moment, self.field
        try:
            parts = {"eta l^3": eta * ell**3, "|m| B": m * B, "t_c": self.time,
                     "l/t_c": self.velocity}
        except (OverflowError, ZeroDivisionError):  # Python floats raise, numpy's do not
            parts = {"eta l^3 / (|m| B)": math.inf}
        for what, v in parts.items():
            if not (math.isfinite(v) and v >= sys.float_info.min):
                raise InputError(f"the scales leave the floating-point range ({what} = {v:g}) "
                                 f"for l = {ell:g} m, |m| = {m:g} A m^2, B = {B:g} T, "
                                 f"eta = {eta:g} Pa s")

    @property
    def time(self) -> float:
        """``t_c = eta l^3 / (m B)`` [s]."""
        return self.viscosity * self.length**3 / (self.moment * self.field)

    @property
    def velocity(self) -> float:
        """Unit of velocity ``l / t_c = m B / (eta l^2)`` [m/s]."""
        return self.length / self.time

    def mason(self, angular_velocity: ArrayLike) -> np.ndarray:
        """Mason number ``Ma = alpha eta l^3 / (m B)`` of a field rotating at ``alpha`` [rad/s]."""
        return np.asarray(angular_velocity) * self.time

    def angular_velocity(self, mason: ArrayLike) -> np.ndarray:
        """Field rotation rate ``alpha`` [rad/s] for a Mason number."""
        return np.asarray(mason) / self.time

    def to_physical_velocity(self, v: ArrayLike) -> np.ndarray:
        """Dimensional velocity [m/s] from a non-dimensional one."""
        return np.asarray(v) * self.velocity

    def to_scaled_velocity(self, v: ArrayLike) -> np.ndarray:
        """Non-dimensional velocity from a dimensional one [m/s]."""
        return np.asarray(v) / self.velocity

    def scale_drag(self, D11: ArrayLike, D12: ArrayLike, D22: ArrayLike
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Non-dimensional drag blocks from dimensional ones (SI)."""
        eta, ell = self.viscosity, self.length
        return (np.asarray(D11) / (eta * ell), np.asarray(D12) / (eta * ell**2),
                np.asarray(D22) / (eta * ell**3))

    def unscale_drag(self, D11: ArrayLike, D12: ArrayLike, D22: ArrayLike
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Dimensional drag blocks (SI) from non-dimensional ones."""
        eta, ell = self.viscosity, self.length
        return (np.asarray(D11) * eta * ell, np.asarray(D12) * eta * ell**2,
                np.asarray(D22) * eta * ell**3)
