"""Simulate only what the scene calls for: decide, before shading, which terms and vectors a scene needs.

:func:`plan` looks at the material, the lights and the viewer — never at the points — and says

- which lights contribute at all (a light that is off, has zero intensity, or meets k_d = k_s = 0
  is skipped);
- whether the ambient term E_a and the specular term E_s are computed (k_a = 0 or I_a = 0 → no
  E_a; k_s = 0 without Fresnel → no E_s);
- for each point light, whether distance compensation 1/(c1 + c2·d + c3·d²) is the identity
  (1, 0, 0 → not computed), a constant 1/c1 (c2 = c3 = 0 → folded into the light's intensity), or
  computed per point;
- whether the light vector l, the view vector v and Blinn's halfway vector h = (l + v)/|l + v| are
  constant (Blinn, 1977: directional lights and a viewer at infinity → h computed once per light).

:func:`explorer.core.integrated.shade` follows the plan: a term the plan skips is not computed.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

from .lights import MIN_ATTENUATION_DENOMINATOR, AmbientLight, DirectionalLight, Light, check_lights
from .material import Material
from .models import ReflectionModel, reflection_model
from .validation import MAX_COORDINATE, Vector3, check_vector
from .vectors import unit_vector


@dataclass(frozen=True)
class LightPlan:
    """What one light needs.

    ``attenuation``: "none" (directional light, or (1, 0, 0)), "constant" (c₂ = c₃ = 0, the factor
    1/c₁ folded into the intensity) or "distance" (per point).  ``halfway``: "none" (Phong),
    "constant" (computed once) or "per point".
    """

    index: int
    kind: str
    active: bool
    skipped_because: str | None
    diffuse: bool
    specular: bool
    attenuation: Literal["none", "constant", "distance"]
    light_vector: Literal["constant", "per point"]
    halfway: Literal["none", "constant", "per point"]
    scale: float  #: 1/c1 for constant attenuation, otherwise 1

    def describe(self) -> str:
        """One line for the UI, e.g. ``light 1 (point): E_d + E_s, 1/(c₁ + c₂·d + c₃·d²) per point``."""
        head = f"light {self.index + 1} ({self.kind})"
        if not self.active:
            return f"{head}: skipped — {self.skipped_because}"
        terms = " + ".join(t for t, on in (("E_d", self.diffuse), ("E_s", self.specular)) if on)
        parts = [terms]
        parts.append({"none": "no attenuation", "constant": "constant attenuation 1/c₁",
                      "distance": "1/(c₁ + c₂·d + c₃·d²) per point"}[self.attenuation])
        if self.specular and self.halfway != "none":
            parts.append("h⃗ constant: computed once" if self.halfway == "constant"
                         else "h⃗ per point")
        return f"{head}: " + ", ".join(parts)


@dataclass(frozen=True)
class ShadingPlan:
    """The terms and vectors a scene needs; ``str(plan)`` is a short report for people.

    >>> import explorer as ex
    >>> p = ex.plan(ex.Material(ks=0.0), [ex.DirectionalLight()], view_direction=(0, 0, -1))
    >>> p.specular, p.lights[0].diffuse
    (False, True)
    """

    model: str                    #: a name in :data:`~explorer.core.models.REFLECTION_MODELS`
    viewer: Literal["local", "infinite"]
    eye: Vector3 | None
    view_vector: Vector3 | None  #: v for a viewer at infinity (towards the viewer), else None
    ambient: bool
    specular: bool
    fresnel: bool
    halfway_constant: bool
    lights: tuple[LightPlan, ...]
    material: Material
    light_sources: tuple[Light, ...]
    ambient_light: AmbientLight
    #: N(h) that multiplies the lobe (1: not normalised; see ``Material.normalized``)
    normalization: float = 1.0
    brdf_cos: bool = False       #: E_s weighted by cos α (and E_d by 1 − W(α) with Fresnel)

    @property
    def reflection(self) -> ReflectionModel:
        """The registry entry of :attr:`model`: its cos β, its name for people."""
        return reflection_model(self.model)

    @property
    def fresnel_per_channel(self) -> bool:
        """W(α) per channel: with Fresnel and a tinted C_s, F = F0 + (1 − F0)(1 − cos α)^5 for each
        channel with F0 = k_s·C_s — a metal's tint fades to white at grazing light.  The core
        writes it as C_s·W(α) + (1 − C_s)·(1 − cos α)^5 (W(α) the Schlick of k_s): the first is
        the term it has for a white C_s, the second one more specular term per light, of colour
        I·(1 − C_s), that is 0 for white C_s (so it is left out there)."""
        return (self.fresnel and self.specular
                and tuple(float(c) for c in self.material.specular_color) != (1.0, 1.0, 1.0))

    @property
    def active_lights(self) -> tuple[LightPlan, ...]:
        """The lights that contribute."""
        return tuple(lp for lp in self.lights if lp.active)

    def summary(self) -> list[str]:
        """Report lines: terms, viewer, one line per light."""
        terms = ["E_a" if self.ambient else None,
                 "E_d" if any(lp.diffuse for lp in self.lights) else None,
                 "E_s" if self.specular else None]
        lines = [f"model: {self.model}; terms: "
                 + (" + ".join(t for t in terms if t) or "none (black)"),
                 "viewer: at infinity, v constant" if self.viewer == "infinite"
                 else "viewer: local, v per point"]
        if self.fresnel and self.specular:
            lines.append("specular weight: Fresnel W(α) (Schlick) instead of k_s"
                         + (", per channel: F0 = k_s·C_s" if self.fresnel_per_channel else ""))
        if self.material.normalized and self.specular:
            lines.append(f"lobe normalised: × {self.reflection.normalization_text} = "
                         f"{self.normalization:.4g}")
        if self.brdf_cos:
            lines.append("BRDF·cos: E_s × cos α" + (", E_d × (1 − W(α))" if self.fresnel else ""))
        if self.reflection.halfway and self.specular:
            lines.append("h⃗ constant: computed once per light (Blinn 1977)"
                         if self.halfway_constant else "h⃗ = (l+v)/|l+v| per point")
        lines.extend(lp.describe() for lp in self.lights)
        return lines

    def __str__(self) -> str:
        return "\n".join(self.summary())


def plan(material: Material, lights: Sequence[Light] | Light, *, ambient: AmbientLight | None = None,
         eye: Sequence[float] | None = None, view_direction: Sequence[float] | None = None,
         model: str = "phong") -> ShadingPlan:
    """Decide which terms and vectors shading this scene needs.

    Exactly one of ``eye`` (local viewer) and ``view_direction`` (viewer at infinity; the
    direction the camera looks) must be given.

    Examples
    --------
    >>> import explorer as ex
    >>> p = ex.plan(ex.Material(), [ex.DirectionalLight()], view_direction=(0, 0, -1),
    ...             model="blinn-phong")
    >>> p.halfway_constant
    True
    >>> print(p.lights[0].describe())
    light 1 (directional): E_d + E_s, no attenuation, h⃗ constant: computed once
    """
    if not isinstance(material, Material):
        raise ValueError(f"material must be an explorer.Material, got {material!r}")
    lights = check_lights(lights)
    if ambient is None:
        ambient = AmbientLight()
    if not isinstance(ambient, AmbientLight):
        raise ValueError(f"ambient must be an explorer.AmbientLight, got {ambient!r}")
    entry = reflection_model(model)
    material = entry.material(material)                 # W(α) for a Fresnel model
    viewer, eye, view_vector = _viewer(eye, view_direction)
    has_color = any(c > 0 for c in material.color)
    plans = tuple(_light_plan(i, light, material, entry, viewer) for i, light in enumerate(lights))
    active = [lp for lp in plans if lp.active]
    return ShadingPlan(
        model=model, viewer=viewer, eye=eye, view_vector=view_vector,  # type: ignore[arg-type]
        ambient=material.ka > 0 and has_color and ambient.intensity > 0 and any(
            c > 0 for c in ambient.color),
        specular=any(lp.specular for lp in active), fresnel=material.fresnel,
        halfway_constant=entry.halfway and bool(active)
        and all(lp.halfway == "constant" for lp in active if lp.specular)
        and any(lp.specular for lp in active),
        lights=plans, material=material, light_sources=lights, ambient_light=ambient,
        normalization=entry.normalization(material.shininess) if material.normalized else 1.0,
        brdf_cos=material.brdf_cos)


def _viewer(eye: Sequence[float] | None,
            view_direction: Sequence[float] | None) -> tuple[str, Vector3 | None, Vector3 | None]:
    """(viewer, eye, v): a local viewer at ``eye``, or one at infinity with v = −view_direction/|…|."""
    if (eye is None) == (view_direction is None):
        raise ValueError("give exactly one of eye (local viewer) and view_direction "
                         "(viewer at infinity)")
    if eye is not None:
        return "local", check_vector("eye", eye, max_abs=MAX_COORDINATE), None
    d = check_vector("view_direction", view_direction, nonzero=True)
    return "infinite", None, unit_vector((-d[0], -d[1], -d[2]))


def _light_plan(i: int, light: Light, material: Material, model: ReflectionModel,
                viewer: str) -> LightPlan:
    """What light ``i`` needs: skipped (and why), its terms, its attenuation and its vectors."""
    diffuse_on = material.kd > 0 and any(c > 0 for c in material.color)
    # with W(α) even C_s = 0 reflects at grazing light: F0 = k_s·C_s = 0 still has (1 − cos α)^5
    specular_on = material.fresnel or (material.ks > 0 and any(c > 0 for c in material.specular_color))
    directional = isinstance(light, DirectionalLight)
    reason = None
    if not light.enabled:
        reason = "switched off"
    elif light.intensity == 0 or not any(c > 0 for c in light.color):
        reason = "zero intensity"
    elif not (diffuse_on or specular_on):
        reason = "k_d = k_s = 0" if material.kd == 0 and material.ks == 0 else "no colour to reflect"
    active = reason is None
    att: Literal["none", "constant", "distance"] = "none"
    scale = 1.0
    if not directional:
        c1, c2, c3 = light.attenuation
        if c2 == 0 and c3 == 0:
            att = "none" if c1 == 1 else "constant"
            scale = 1.0 / max(c1, MIN_ATTENUATION_DENOMINATOR)   # as attenuation() floors it
        else:
            att = "distance"
    spec = active and specular_on
    halfway: Literal["none", "constant", "per point"] = "none"
    if spec and model.halfway:                          # l and v both constant: h⃗ once (Blinn 1977)
        halfway = "constant" if directional and viewer == "infinite" else "per point"
    return LightPlan(index=i, kind=light.kind, active=active, skipped_because=reason,
                     diffuse=active and diffuse_on, specular=spec, attenuation=att,
                     light_vector="constant" if directional else "per point",
                     halfway=halfway, scale=scale)
