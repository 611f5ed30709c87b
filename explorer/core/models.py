"""The reflection models of the specular term, as a registry: E_s = I·C_s·k_s·(cos β)^h.

The models differ only in what cos β is and whether k_s is the constant of the lecture or
Phong's original W(α).  Each is one :class:`ReflectionModel` entry in :data:`REFLECTION_MODELS`;
the plan, the evaluator, the renderer, the probe, the lobe plot, the page and the tests iterate
the registry, so a new model is one cosine function and one :func:`register` call — from outside
the package too: every check of a model's name reads the registry when it runs (:data:`MODELS`
is a live view of its names, never a copy).  A cosine is a
scalar function of n·l, n·v and l·v compiled with numba for :data:`COSINE_SIGNATURE`: the
evaluator's compiled loop over points calls it at every point (it is its one definition).

=================  ========================  ==========================================  ==========
name               cos β                     scalar form (unit n, l, v)                  weight
=================  ========================  ==========================================  ==========
``phong``          r·v, r = 2n(n·l) − l      2(n·l)(n·v) − l·v                           k_s
``blinn-phong``    n·h⃗, h⃗ = (l+v)/|l+v|      (n·l + n·v)/√(2 + 2 l·v)                    k_s
``phong-fresnel``  r·v                       2(n·l)(n·v) − l·v                           W(α)
=================  ========================  ==========================================  ==========

The scalar forms need only n·l, n·v and l·v per point: r and h⃗ are never built.

>>> [m.title for m in REFLECTION_MODELS.values()]
['Phong', 'Blinn-Phong', 'Phong with W(α)']
>>> reflection_model("blinn-phong").lobe
'(n·h⃗)^h'
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, replace

import numpy as np
from numba import types

from .jit import njit
from .material import Material
from .pointwise import COSINE_SIGNATURE, COSINE_TYPE, Cosine
from .shading import MIN_HALFWAY_LENGTH2, matched_blinn_exponent
from .validation import check_choice


@njit(COSINE_SIGNATURE, nogil=True, error_model="numpy")
def r_dot_v(n_dot_l: float, n_dot_v: float, l_dot_v: float) -> tuple[float, bool]:
    """Phong's cos β = r·v = (2n(n·l) − l)·v = 2(n·l)(n·v) − l·v; defined everywhere.

    >>> r_dot_v(1.0, 1.0, 1.0)
    (1.0, True)
    """
    return n_dot_v * 2.0 * n_dot_l - l_dot_v, True


def phong_normalization(shininess: float) -> float:
    """N(h) = (h + 2)/2 for Phong's lobe: ∫ (r·v)^h cos θ dω = 2π/(h + 2) at normal incidence,
    against π for Lambert's cos α, so k_s·(h + 2)/2·(r·v)^h reflects k_s of the light.

    >>> phong_normalization(30.0)
    16.0
    """
    return (shininess + 2.0) / 2.0


def blinn_normalization(shininess: float) -> float:
    """N(h) ≈ (h + 8)/8 for Blinn-Phong's lobe (n·h⃗)^h, the usual approximation of its integral
    (Akenine-Möller et al., *Real-Time Rendering*).

    >>> blinn_normalization(120.0)
    16.0
    """
    return (shininess + 8.0) / 8.0


@njit(COSINE_SIGNATURE, nogil=True, error_model="numpy")
def n_dot_halfway(n_dot_l: float, n_dot_v: float, l_dot_v: float) -> tuple[float, bool]:
    """Blinn's cos β = n·h⃗ = (n·l + n·v)/|l + v| with |l + v|² = 2 + 2 l·v.

    Defined where h⃗ is, |l + v|² > :data:`~explorer.core.shading.MIN_HALFWAY_LENGTH2`;
    elsewhere the light is opposite the viewer and cos β is a finite value the caller ignores.
    As l → −v the sum 2 + 2 l·v cancels: n·h⃗ then carries a relative error of about
    2ε/|l + v|² (ε = 2⁻⁵²) — only at grazing highlights seen from behind the surface.

    >>> n_dot_halfway(1.0, 1.0, 1.0), n_dot_halfway(0.0, 0.0, -1.0)[1]
    ((1.0, True), False)
    """
    len2 = l_dot_v * 2.0 + 2.0                                # |l + v|²
    return (n_dot_l + n_dot_v) / np.sqrt(max(len2, MIN_HALFWAY_LENGTH2)), len2 > MIN_HALFWAY_LENGTH2


@njit(types.void(COSINE_TYPE, *[types.float64[::1]] * 4, types.boolean[::1]), nogil=True)
def _cosines(cosine: Cosine, n_dot_l: np.ndarray, n_dot_v: np.ndarray, l_dot_v: np.ndarray,
             out: np.ndarray, defined: np.ndarray) -> None:
    for i in range(out.size):
        out[i], defined[i] = cosine(n_dot_l[i], n_dot_v[i], l_dot_v[i])


def cos_beta(model: str, n_dot_l: np.ndarray, n_dot_v: np.ndarray,
             l_dot_v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(cos β, defined) of ``model`` for arrays of n·l, n·v and l·v (broadcast), by the
    registry's scalar cosine — for plots and probes; the evaluator calls it point by point.

    >>> c, ok = cos_beta("blinn-phong", np.array([1.0, 0.0]), np.array([1.0, 0.0]), np.array([1.0, -1.0]))
    >>> c[0].item(), ok.tolist()
    (1.0, [True, False])
    """
    a, b, c = (np.ascontiguousarray(x, dtype=np.float64).ravel()
               for x in np.broadcast_arrays(n_dot_l, n_dot_v, l_dot_v))
    shape = np.broadcast_shapes(np.shape(n_dot_l), np.shape(n_dot_v), np.shape(l_dot_v))
    out, defined = np.empty(a.size), np.empty(a.size, dtype=np.bool_)
    _cosines(reflection_model(model).cosine, a, b, c, out, defined)
    return out.reshape(shape), defined.reshape(shape)


@dataclass(frozen=True)
class ReflectionModel:
    """One entry of the registry: what cos β is, how it is written, and the specular weight."""

    name: str             #: the key used in scenes, files, links and the API, e.g. "phong"
    title: str            #: for people, e.g. "Phong"
    cosine: Cosine        #: cos β per point from n·l, n·v and l·v (compiled for COSINE_SIGNATURE)
    cosine_text: str      #: cos β for people, ``{i}`` standing for the light's index: "r{i}·v"
    cosine_tex: str       #: the same in TeX: "r_{i}\\cdot v"
    halfway: bool         #: cos β = n·h⃗: h⃗ is constant when l and v are (Blinn 1977)
    fresnel: bool         #: W(α) in place of the constant k_s (Phong's original formula)
    definition: str       #: the vectors and weights it uses, for a view's subtitle
    source: str           #: where the model comes from
    #: the lobe's normalisation N(h): k_s·N(h)·lobe reflects k_s of the light at normal incidence,
    #: in the units in which E_d = I·C_d·k_d·cos α reflects k_d (∫ lobe·cos θ dω = π/N(h))
    normalization: Callable[[float], float] = lambda h: 1.0
    normalization_text: str = "1"           #: N(h) for people, e.g. "(h+2)/2"
    matched_exponent: Callable[[float], float] | None = None   #: h' with the highlight of Phong's h

    @property
    def lobe(self) -> str:
        """The lobe as text, e.g. ``(r·v)^h``."""
        return f"({self.cosine_symbol})^h"

    @property
    def cosine_symbol(self) -> str:
        """Which scalar product cos β is, e.g. ``r·v`` or ``n·h⃗``."""
        return self.cosine_text.replace("{i}", "")

    def text(self, i: str = "") -> str:
        """cos β for light ``i`` (a subscript such as "₁"), e.g. ``r₁·v``."""
        return self.cosine_text.replace("{i}", i)

    def tex(self, i: int | str | None = None) -> str:
        """cos β in TeX for light ``i`` (no index when None), e.g. ``r_{1}\\cdot v``."""
        return self.cosine_tex.replace("_{i}", "") if i is None else self.cosine_tex.replace(
            "{i}", "{" + str(i) + "}")

    @property
    def weight(self) -> str:
        """The specular weight as text: ``k_s`` or ``W(α)``."""
        return "W(α)" if self.fresnel else "k_s"

    @property
    def heading(self) -> str:
        """Title and lobe, for a view or a panel, e.g. ``Phong (r·v)^h``."""
        return f"{self.title} {self.lobe}"

    def material(self, material: Material) -> Material:
        """The material this model shades: with W(α) for a Fresnel model, else as given."""
        return replace(material, fresnel=True) if self.fresnel and not material.fresnel else material


#: name → model, in the order the page and the reports list them (the built-in ones below first).
REFLECTION_MODELS: dict[str, ReflectionModel] = {}
#: A model's name: it is typed in scene files, links and on the command line (which lower-cases it).
MODEL_NAME = re.compile(r"[a-z][a-z0-9_-]{0,39}")


class RegisteredNames(Sequence[str]):
    """The names in :data:`REFLECTION_MODELS` in its order, read from it at each use — a live view,
    so a check written ``check_choice("model", name, MODELS)`` knows a model registered after the
    check's module was imported.

    >>> "phong" in MODELS, "cook-torrance" in MODELS, MODELS[:2]
    (True, False, ('phong', 'blinn-phong'))
    """

    def __getitem__(self, index: int | slice) -> str | tuple[str, ...]:  # type: ignore[override]
        return tuple(REFLECTION_MODELS)[index]

    def __len__(self) -> int:
        return len(REFLECTION_MODELS)

    def __iter__(self) -> Iterator[str]:
        return iter(tuple(REFLECTION_MODELS))

    def __contains__(self, name: object) -> bool:
        return isinstance(name, str) and name in REFLECTION_MODELS

    def __eq__(self, other: object) -> bool:
        return isinstance(other, (tuple, list, RegisteredNames)) and tuple(self) == tuple(other)

    __hash__ = None  # type: ignore[assignment]   # it changes: not a key

    def __repr__(self) -> str:
        return repr(tuple(REFLECTION_MODELS))


#: The registered names, live (scene files, links, lessons, the CLI and the page accept these).
MODELS: Sequence[str] = RegisteredNames()


def register(model: ReflectionModel) -> ReflectionModel:
    """Add ``model`` to :data:`REFLECTION_MODELS`: its name new (and a :data:`MODEL_NAME`), its
    cosine compiled with numba for :data:`COSINE_SIGNATURE` (the evaluator's loop calls it)."""
    if not isinstance(model, ReflectionModel):
        raise ValueError(f"register takes an explorer.core.models.ReflectionModel, got {model!r}")
    if not isinstance(model.name, str) or not MODEL_NAME.fullmatch(model.name):
        raise ValueError("a reflection model's name is 1 to 40 lower-case letters, digits, '-' and '_', "
                         f"starting with a letter, got {model.name!r}")
    if model.name in REFLECTION_MODELS:
        raise ValueError(f"reflection model {model.name!r} is already registered")
    if tuple(COSINE_SIGNATURE.args) not in [tuple(s) for s in getattr(model.cosine, "signatures", ())]:
        raise ValueError(f"reflection model {model.name!r}: the cosine must be compiled as "
                         f"numba.njit(COSINE_SIGNATURE), got {model.cosine!r}")
    REFLECTION_MODELS[model.name] = model
    return model


def unregister(name: str) -> ReflectionModel:
    """Remove the model ``name`` that :func:`register` added, and return it (the built-in ones,
    :data:`BUILTIN_MODELS`, stay: scenes default to them)."""
    check_choice("model", name, MODELS)
    if name in BUILTIN_MODELS:
        raise ValueError(f"{name!r} is a built-in reflection model ({', '.join(BUILTIN_MODELS)}): "
                         "it cannot be unregistered")
    return REFLECTION_MODELS.pop(name)


def reflection_model(name: str) -> ReflectionModel:
    """The registered model called ``name``; a clear error naming the registered ones otherwise."""
    check_choice("model", name, MODELS)
    return REFLECTION_MODELS[name]


register(ReflectionModel("phong", "Phong", r_dot_v, "r{i}·v", r"r_{i}\cdot v", halfway=False,
                         fresnel=False, definition="r = 2n(n·l) − l", source="Phong 1975",
                         normalization=phong_normalization, normalization_text="(h+2)/2"))
register(ReflectionModel("blinn-phong", "Blinn-Phong", n_dot_halfway, "n·h⃗{i}", r"n\cdot\vec{h}_{i}",
                         halfway=True, fresnel=False, definition="h⃗ = (l + v)/|l + v|", source="Blinn 1977",
                         normalization=blinn_normalization, normalization_text="(h+8)/8",
                         matched_exponent=matched_blinn_exponent))
register(ReflectionModel("phong-fresnel", "Phong with W(α)", r_dot_v, "r{i}·v", r"r_{i}\cdot v",
                         halfway=False, fresnel=True,
                         definition="r = 2n(n·l) − l, W(α) = k_s + (1 − k_s)(1 − cos α)⁵",
                         source="Phong 1975 with Schlick's W(α), 1994",
                         normalization=phong_normalization, normalization_text="(h+2)/2"))

#: The models the package defines (the entries above): always registered.
BUILTIN_MODELS: tuple[str, ...] = tuple(REFLECTION_MODELS)
