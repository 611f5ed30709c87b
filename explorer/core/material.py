"""The material of the lecture's integrated model: colours and the coefficients k_a, k_d, k_s, h.

- C_d  ``color``           diffuse (material) colour, RGB in [0, 1]
- k_a  ``ka``              ambient coefficient, 0.0 … 1.0
- k_d  ``kd``              diffuse coefficient, 0.0 … 1.0
- k_s  ``ks``              specular coefficient, 0.0 … 1.0
- h    ``shininess``       highlight/specularity exponent (lecture: 5 … 500; any h >= 0 allowed)
- C_s  ``specular_color``  highlight colour (white by default: the highlight takes the light's colour)
- W(α) ``fresnel``         replace the constant k_s by Schlick's W(α) (the seed's note 2 replaces
                           C_s·k_s; here C_s stays, and E_d keeps k_d: no (1 − W) on it unless
                           ``brdf_cos``)
-      ``normalized``      multiply the lobe by its normalisation, (h + 2)/2 for Phong and about
                           (h + 8)/8 for Blinn-Phong: then the highlight reflects k_s of the light,
                           as the diffuse term reflects k_d, whatever h (Lewis 1994)
-      ``brdf_cos``        the BRDF·cos form: E_s is weighted by cos α = n·l like E_d (no step at
                           the terminator), and with W(α) E_d by (1 − W(α))
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from .validation import Vector3, check_color, check_real

#: Largest exponent accepted.  Far past the lecture's 500; (r·v)^h underflows cleanly to 0 there.
MAX_SHININESS = 1.0e6


@dataclass(frozen=True)
class Material:
    """Surface reflectance of the Phong model.

    Examples
    --------
    >>> from explorer import Material
    >>> Material(color=(0.8, 0.4, 0.2), ka=0.1, kd=0.6, ks=0.3, shininess=50.0).kd
    0.6
    >>> Material(ks=1.5)
    Traceback (most recent call last):
    ...
    ValueError: ks must be a number in [0, 1], got 1.5
    """

    color: Vector3 = (0.8, 0.4, 0.2)
    ka: float = 0.1
    kd: float = 0.6
    ks: float = 0.3
    shininess: float = 50.0
    specular_color: Vector3 = (1.0, 1.0, 1.0)
    fresnel: bool = False
    normalized: bool = False
    brdf_cos: bool = False

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "color", check_color("color", self.color))
        set_(self, "specular_color", check_color("specular_color", self.specular_color))
        for name in ("ka", "kd", "ks"):
            set_(self, name, check_real(name, getattr(self, name), low=0.0, high=1.0))
        set_(self, "shininess", check_real("shininess", self.shininess, low=0.0,
                                           high=MAX_SHININESS))
        for name in ("fresnel", "normalized", "brdf_cos"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"{name} must be true or false, got {getattr(self, name)!r}")

    def with_(self, **changes: object) -> Material:
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)
