"""``explorer render``: a scene file (or a PNG written by it) → a labelled, side-by-side PNG.

    explorer render explorer/scenes/sphere.toml -o sphere.png
    explorer render sphere.png -o again.png                   # the same picture again
    explorer render sphere.toml -o flat.png --shading flat --diff --size 256x256

The scene's ``[view]`` table says which models (Phong, Blinn-Phong), shading, size and display to
use; the options here override it, and the scene *after* the overrides is embedded in the PNG.
Bad input (missing file, bad TOML, bad option) prints one line on stderr and exits with 2.
"""

from __future__ import annotations

import argparse
import os
import re
import sys
import time
from dataclasses import replace
from typing import Any

from ..core.limits import VIEW_SIDE_RANGE
from ..core.models import MODELS
from ..core.scene import DISPLAYS, SHADINGS

EXIT_BAD_INPUT = 2

#: The spellings people type for Blinn-Phong (every registered model is also its own name).
_MODEL_ALIASES = {"blinn": "blinn-phong", "blinnphong": "blinn-phong", "blinn_phong": "blinn-phong"}


def _size(text: str) -> tuple[int, int]:
    match = re.fullmatch(r"\s*(\d+)\s*[xX×]\s*(\d+)\s*", text)
    if not match:
        raise argparse.ArgumentTypeError(f"size must be WIDTHxHEIGHT in pixels, e.g. 512x512, "
                                         f"got {text!r}")
    w, h = int(match[1]), int(match[2])
    low, high = VIEW_SIDE_RANGE
    if not (low <= w <= high and low <= h <= high):
        raise argparse.ArgumentTypeError(f"width and height must be in [{low}, {high}], got {text!r}")
    return w, h


def _models(values: list[str] | None) -> tuple[str, ...] | None:
    """``--model phong --model blinn`` or ``--model phong,blinn-phong`` → ('phong', 'blinn-phong')."""
    if not values:
        return None
    out: list[str] = []
    for value in values:
        for name in filter(None, (v.strip().lower() for v in value.split(","))):
            model = name if name in MODELS else _MODEL_ALIASES.get(name)
            if model is None:
                raise ValueError(f"--model must be one of {', '.join(MODELS)}, got {name!r}")
            if model in out:
                raise ValueError(f"--model {name!r} given twice")
            out.append(model)
    if not out:
        raise ValueError(f"--model needs a model name ({', '.join(MODELS)})")
    return tuple(out)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``explorer render``."""
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.epilog = ("The scene (after the overrides) is embedded in the PNG, so\n"
                     "'explorer render OUT.png -o AGAIN.png' renders the same picture again.")
    parser.add_argument("source", metavar="SCENE",
                        help="a scene file (.toml) or a PNG written by 'explorer render' / the web UI")
    parser.add_argument("-o", "--output", required=True, metavar="OUT.png", help="the PNG to write")
    parser.add_argument("--shading", choices=SHADINGS,
                        help="flat, vertex (per-vertex, Gouraud) or pixel (per-pixel, Phong shading)")
    parser.add_argument("--model", action="append", metavar="MODEL",
                        help="reflection model(s) side by side: phong, blinn-phong (repeat the "
                             "option or give a comma list; one or two)")
    parser.add_argument("--size", type=_size, metavar="WxH", help="size of each panel, e.g. 512x512")
    parser.add_argument("--display", choices=DISPLAYS,
                        help="clamp (values > 1 cut to 1, linear values as codes), tonemap, or "
                             "srgb (cut to 1, then sRGB-encoded: the screen shows the linear E)")
    parser.add_argument("--diff", action=argparse.BooleanOptionalAction, default=None,
                        help="add a heat-map panel |Phong − Blinn-Phong| with a colour bar")
    parser.add_argument("--mark-clipped", action=argparse.BooleanOptionalAction, default=None,
                        help="with the clamp or srgb display, paint clipped pixels (some channel > 1) "
                             "magenta")
    parser.add_argument("--scale", type=int, default=None, metavar="N",
                        help="magnify the panels N× (1…8, nearest neighbour)")
    parser.add_argument("--save-scene", metavar="SCENE.toml",
                        help="also write the scene (after the overrides) as a scene file")
    add_raster_argument(parser)


def add_raster_argument(parser: argparse.ArgumentParser) -> None:
    """``--raster numba|vtk`` (``explorer render`` and ``explorer serve``)."""
    from ..renderer.zbuffer import RASTER_VARIABLE, RASTERS

    parser.add_argument("--raster", choices=RASTERS, default=None,
                        help="what draws the triangle ids: numba (compiled, no system GL needed) or "
                             f"vtk (VTK through EGL/OpenGL, needs Mesa's libEGL); default "
                             f"${RASTER_VARIABLE}, else numba")


def _fail(message: str) -> int:
    print(f"explorer render: {message}", file=sys.stderr)
    return EXIT_BAD_INPUT


def load_source(path: str | os.PathLike[str]) -> tuple[Any, dict[str, Any]]:
    """(scene, composition options) from a scene file or a PNG with an embedded scene.

    Only a regular file is read (a named pipe would block); a ValueError names the path.
    """
    from ..io.scenefile import load_scene
    from ..io.userfiles import open_regular
    from .pngmeta import OPTION_DEFAULTS, PNG_SIGNATURE, read_embedded

    if not isinstance(path, (str, os.PathLike)):
        raise ValueError(f"expected the path of a scene file or a PNG, got {type(path).__name__}")
    try:
        with open_regular(path, "a scene file or a PNG") as f:     # a UserFileError names the path
            png = f.read(len(PNG_SIGNATURE)) == PNG_SIGNATURE
    except OSError as exc:
        raise ValueError(f"{os.fspath(path)}: cannot read the file ({exc.strerror or exc})") from None
    if png:
        return read_embedded(path)
    return load_scene(path), dict(OPTION_DEFAULTS)


def apply_overrides(scene: Any, args: argparse.Namespace) -> Any:
    """The scene with the command line's ``--shading/--model/--size/--display`` in its view."""
    changes: dict[str, Any] = {}
    if args.shading is not None:
        changes["shading"] = args.shading
    models = _models(args.model)
    if models is not None:
        changes["models"] = models
    if args.size is not None:
        changes["size"] = tuple(args.size)
    if args.display is not None:
        changes["display"] = args.display
    if not changes:
        return scene
    return scene.with_(view=replace(scene.view, **changes))


def _options(stored: dict[str, Any], args: argparse.Namespace) -> dict[str, Any]:
    options = dict(stored)
    for key in ("diff", "mark_clipped", "scale"):
        value = getattr(args, key)
        if value is not None:
            options[key] = value
    if not isinstance(options["scale"], int) or not 1 <= options["scale"] <= 8:
        raise ValueError(f"--scale must be a whole number in [1, 8], got {options['scale']!r}")
    return options


def render_frames(scene: Any, raster: str | None = None) -> dict[str, Any]:
    """model → Frame for the scene's ``view.models`` with its shading and size (raster shared),
    the ids drawn by ``raster`` ("numba" or "vtk"; default
    :func:`~explorer.renderer.zbuffer.default_raster`)."""
    from ..renderer.render import Renderer

    view = scene.view
    return Renderer(raster=raster).render_models(scene, models=view.models, shading=view.shading,
                                    window_size=tuple(view.size))


def run(args: argparse.Namespace) -> int:
    """Load, override, render, compose, write. Returns 0, or 2 for bad input (message on stderr)."""
    start = time.perf_counter()
    try:
        scene, stored = load_source(args.source)
        scene = apply_overrides(scene, args)
        options = _options(stored, args)
        if options["diff"] and len(scene.view.models) < 2:
            origin = "--diff" if args.diff else "the PNG's stored --diff"
            raise ValueError(f"{origin} needs two models side by side (phong and blinn-phong), "
                             f"the scene has only {scene.view.models[0]} (use --no-diff)")
    except ValueError as exc:          # SceneFileError, PngSceneError and bad options included
        return _fail(str(exc))

    from .compose import caption_for, side_by_side
    from .pngmeta import save_png

    try:
        frames = render_frames(scene, args.raster)
    except ValueError as exc:          # a mesh file that is missing or not a mesh, an empty mesh…
        return _fail(f"{args.source}: cannot render this scene: {exc}")
    image = side_by_side(frames, display=scene.view.display, diff=options["diff"],
                         caption=caption_for(scene), mark_clipped=options["mark_clipped"],
                         scale=options["scale"])
    try:
        save_png(image, args.output, scene, options=options)
    except OSError as exc:             # the path as given, never the temporary file
        return _fail(f"cannot write {args.output}: {exc.strerror or exc}")
    if args.save_scene:
        from ..io.scenefile import save_scene

        try:
            save_scene(scene, args.save_scene)
        except ValueError as exc:      # SceneFileError, naming the scene file
            return _fail(str(exc))
    shading = {"pixel": "per-pixel", "vertex": "per-vertex", "flat": "flat"}[scene.view.shading]
    w, h = scene.view.size
    print(f"wrote {args.output} ({image.width}×{image.height}): {' | '.join(frames)}, {shading}, "
          f"{w}×{h} per panel{', with |Δ| panel' if options['diff'] else ''} "
          f"in {time.perf_counter() - start:.2f} s")
    return 0
