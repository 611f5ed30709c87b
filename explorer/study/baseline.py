"""The baseline a user would otherwise pick: the same scene lit by PyVista/VTK's own OpenGL lighting.

VTK 9.7 lights every fragment (its "gouraud" and "phong" interpolation give the same pixels) with
Phong's r·v and a local viewer — so its image can be compared with our per-pixel Phong.  To make
the two scenes the same:

- material: VTK's ambient, diffuse, specular coefficients = k_a, k_d, k_s; specular power = h;
  ambient and diffuse colour = C_d, specular colour = C_s (VTK's ``SetColor`` would set all three);
- lights: our point lights as VTK *scene* lights, positional, cone angle 90° (no spot), attenuation
  (c1, c2, c3) as VTK's attenuation values, colour and intensity the same; no light kit;
- ambient: VTK adds k_a·(ambient colour) with no light involved, which is E_a = I_a·C_d·k_a for
  our white ambient light of intensity 1;
- normals: the mesh's ``Normals`` as VTK's active point normals; two-sided lighting on (VTK's
  default, ours too); anti-aliasing off in both; no gamma (linear 1.0 → 255) in both.

What still differs is listed in :data:`DIFFERENCES` and written into the report.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from ..core.lights import PointLight
from ..core.scene import Scene
from .scenes import study_scene
from .timing import CaseTimes, frame_sample, moved_camera

DIFFERENCES = """\
What still differs: VTK computes in 32-bit floats on Mesa's llvmpipe (we use float64);
it interpolates the normal across the triangle in view coordinates and we at the exact ray–triangle
hit — both perspective-correct, so they agree to rounding; VTK writes 8 bits per channel
(clamped), our image is converted by `Frame.to_uint8("clamp")`; along the silhouette the two
rasterizations may decide a pixel centre differently (those one-pixel borders are left out of
the comparison: only pixels whose 3×3 neighbourhood is covered in both images count)."""


def vtk_plotter(scene: Scene, mesh: Any, size: tuple[int, int]) -> Any:
    """An off-screen PyVista plotter showing ``mesh`` lit like ``scene`` (see the module docstring)."""
    import pyvista as pv

    mat = scene.material
    if scene.viewer != "local" or mat.fresnel or not all(isinstance(li, PointLight) for li in scene.lights):
        raise ValueError("the VTK baseline needs point lights, a local viewer and no Fresnel term")
    plotter = pv.Plotter(off_screen=True, window_size=list(size), lighting="none")
    plotter.disable_anti_aliasing()
    plotter.set_background("black")
    surface = mesh.copy()
    surface.point_data.active_normals_name = "Normals"
    actor = plotter.add_mesh(surface, color=mat.color, ambient=mat.ka, diffuse=mat.kd,
                             specular=mat.ks, specular_power=mat.shininess, smooth_shading=True,
                             interpolation="phong", scalars=None)
    prop = actor.prop
    prop.ambient_color = tuple(c * a for c, a in zip(mat.color, scene.ambient.radiance, strict=True))
    prop.specular_color = mat.specular_color
    for light in scene.lights:
        if not light.enabled:
            continue
        plotter.add_light(pv.Light(position=light.position, focal_point=(0.0, 0.0, 0.0),
                                   color=light.color, intensity=light.intensity, positional=True,
                                   cone_angle=90.0, attenuation_values=light.attenuation,
                                   light_type="scene light"))
    set_camera(plotter, scene)
    return plotter


def set_camera(plotter: Any, scene: Scene) -> None:
    cam = plotter.camera
    c = scene.camera
    cam.position, cam.focal_point, cam.up = c.position, c.focal_point, c.view_up
    cam.view_angle = c.view_angle
    cam.parallel_projection = c.parallel_projection
    cam.parallel_scale = c.parallel_scale
    plotter.renderer.ResetCameraClippingRange()


def vtk_frame(plotter: Any) -> np.ndarray:
    """Render and read back the image: (H, W, 3) uint8, row 0 at the top."""
    plotter.render()
    return np.asarray(plotter.screenshot(return_img=True))[..., :3]


def difference_levels(ours: np.ndarray, theirs: np.ndarray,
                      mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(|ours − theirs| in 8-bit levels, mean over R, G, B as in :func:`explorer.renderer.compare.compare`,
    (H, W)); (pixels compared, (H, W) bool).

    Compared are pixels whose 3×3 neighbourhood is covered in both images (see :data:`DIFFERENCES`).
    """
    both = mask & theirs.any(axis=-1)
    inner = both.copy()
    inner[1:-1, 1:-1] &= both[:-2, 1:-1] & both[2:, 1:-1] & both[1:-1, :-2] & both[1:-1, 2:] \
        & both[:-2, :-2] & both[:-2, 2:] & both[2:, :-2] & both[2:, 2:]
    inner[[0, -1], :] = False
    inner[:, [0, -1]] = False
    diff = np.abs(ours.astype(np.int16) - theirs.astype(np.int16)).mean(axis=-1)
    return np.where(inner, diff, 0.0), inner


def vtk_section(study: Any) -> None:
    """Section 5: VTK's time per frame and its difference to our per-pixel Phong.

    Each round draws one VTK frame and one of ours, both from a fresh camera position; the
    ratio VTK/ours is the median of the per-round ratios (see :mod:`explorer.study.timing`).
    """
    from ..renderer.meshes import build_mesh

    config = study.config
    size, repeats = config.size, config.repeats
    for res in config.vtk_resolutions:
        scene = study_scene("sphere", res)
        mesh = build_mesh(scene.mesh)
        ours = study.renderer.render(scene, shading="pixel", model="phong", window_size=size)
        plotter = vtk_plotter(scene, mesh, size)
        vtk_times, mine = CaseTimes(), CaseTimes()
        try:
            theirs = vtk_frame(plotter)                       # first frame: untimed (set-up)
            for _ in range(repeats):
                set_camera(plotter, scene.with_(camera=moved_camera(scene.camera)))
                t0 = time.perf_counter()
                vtk_frame(plotter)
                vtk_times.frame.append(time.perf_counter() - t0)
                vtk_times.shade.append(vtk_times.frame[-1])   # VTK lights while it draws
                wall, shade = frame_sample(study.renderer, scene, "pixel", "phong", size)
                mine.frame.append(wall)
                mine.shade.append(shade)
        finally:
            plotter.close()
        ours_u8 = ours.to_uint8("clamp")
        diff, compared = difference_levels(ours_u8, theirs, ours.mask)
        d = diff[compared]
        common = dict(section="vtk", surface="sphere", model="phong", shading="pixel", resolution=res,
                      width=size[0], height=size[1], repeats=repeats, triangles=int(mesh.n_cells),
                      vertices=int(mesh.n_points), covered_pixels=int(ours.mask.sum()))
        study.add(variant=VTK_LABEL, **common,
                  **{k: v for k, v in vtk_times.columns().items() if k.startswith("frame")},
                  **{k: v for k, v in vtk_times.ratios(mine, OURS_LABEL).items() if k != "shade_ratio"},
                  err_mean=float(d.mean()), err_p99=float(np.percentile(d, 99)), err_max=float(d.max()))
        study.add(variant=OURS_LABEL, **common, **mine.columns())
        if res == config.mid_resolution or "vtk" not in study.result.images:
            study.result.images.update(vtk=theirs, ours=ours_u8, diff=diff)
        study.progress(f"VTK baseline r={res}")
    study.result.meta["vtk_notes"] = DIFFERENCES


VTK_LABEL = "VTK's own lighting (per fragment, Phong)"
OURS_LABEL = "ours, per-pixel Phong"
