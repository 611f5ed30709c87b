"""The page's keys that no scene decides: their first values, and the menus built from registries."""

from __future__ import annotations

from typing import Any

from ...core.models import REFLECTION_MODELS
from ...core.scene import BUILTIN_MESHES
from .fit import MAX_SIDE_ITEMS
from .state import LIGHT_SLOTS, NO_MODEL

TITLE = "Lighting Explorer"


def model_items(second: bool = False) -> list[dict[str, str]]:
    """A view's drop-down of reflection models: every registered one (and "none" for the second)."""
    items = [{"title": m.title, "value": m.name} for m in REFLECTION_MODELS.values()]
    return [*items, {"title": "none (one view)", "value": NO_MODEL}] if second else items


def mesh_items(file_name: str = "") -> list[dict[str, str]]:
    """The mesh drop-down: the built-in meshes, and the uploaded file if there is one."""
    items = [{"title": name, "value": name} for name in BUILTIN_MESHES]
    return [*items, {"title": f"file: {file_name}", "value": "file"}] if file_name else items


def initial_state() -> dict[str, Any]:
    """Every page key besides the scene's and the options' (:meth:`Session.state`), as a page opens."""
    return {
        "error": "", "busy": False, "busy_message": "", "projector": False, "drawer": True,
        "img_a": "", "img_b": "", "img_diff": "", "img_seq": 0, "tint": None, "diff_bar": "",
        "diff_scale": 0, "diff_max": 0,
        "time_a": "", "time_b": "", "plan_a": [], "plan_b": [],
        "clipped_a": "", "clipped_b": "", "frame_count": 0, "scene_seq": 0, "shown_seq": 0, "share_param": "",
        "view_w": 512, "view_h": 512, "view_full": 512, "view_fit": None, "view_fit_shown": None,
        "refining": False, "max_side_items": MAX_SIDE_ITEMS, "trame__title": TITLE,
        "probe": None, "lobe_plot": "", "lobe_text": "", "albedo_plot": "", "albedo_text": "",
        "formula_img": "", "formula_text": "", "formula_note": "", "mesh_upload": None,
        "scene_upload": None, "upload_note": "", "mesh_items": mesh_items(), "model_items": model_items(),
        "model_b_items": model_items(second=True), "open_panels": [], "follower_count": 0,
        **{f"l{i}_att_plot": "" for i in range(LIGHT_SLOTS)},
        **{f"l{i}_att_text": "" for i in range(LIGHT_SLOTS)},
    }
