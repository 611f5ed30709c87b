"""The lessons' Markdown as HTML: CommonMark through markdown-it-py, plus the lecture's formulas.

markdown-it-py (the CommonMark parser Jupyter and MyST use) reads the Markdown, with
mdit-py-plugins' ``dollarmath`` for the formulas; this module sets the formulas the lecture's way
and keeps the course closed:

- **Formulas.** ``$...$`` inline and ``$$...$$`` on lines of their own (a display formula) are read
  before emphasis, so ``_`` and ``*`` inside them are maths, not markup.  A formula uses the
  lecture's plain notation with two conveniences: ``X_ab`` (or ``X_{a,b}``) sets a subscript and
  ``x^h`` (or ``x^{...}`` / ``x^(...)``) a superscript, so ``$E_d = I·C_d·k_d·cos α$`` renders as
  E<sub>d</sub> = I·C<sub>d</sub>·k<sub>d</sub>·cos α; TeX's spaces ``\\quad`` and ``\\qquad``
  become one and two em spaces.
- **Nothing executed.** Raw HTML is escaped (markdown-it's ``html`` option off), images and
  ``<autolinks>`` are off: a lesson file cannot inject HTML or script into the web page or the
  handout, and the page never fetches anything.
- **Links stay inside the course.** ``[text](#anchor)`` and relative paths
  (``[text](02-diffuse.html)``) become links; anything that leaves it -- another host
  (``//host/…``, ``https:``), another scheme (``javascript:``, ``data:``, ``file:``), an absolute
  path -- is written as plain text, ``text (address)``, since the explorer and its handouts work
  offline and never reach the network.

>>> print(markdown_to_html("Ambient: $E_a = C_d·k_a$, *constant*."))
<p>Ambient: <span class="formula">E<sub>a</sub> = C<sub>d</sub>·k<sub>a</sub></span>, <em>constant</em>.</p>
"""

from __future__ import annotations

import html
import re
from collections.abc import MutableMapping, Sequence
from typing import Any

from markdown_it import MarkdownIt
from markdown_it.renderer import RendererHTML
from markdown_it.token import Token
from mdit_py_plugins.dollarmath import dollarmath_plugin

_SUB = re.compile(r"_(\{[^{}]*\}|[A-Za-z0-9α-ω]+)")
_SUP = re.compile(r"\^(\{[^{}]*\}|\([^()]*\)|[A-Za-z0-9α-ω.]+)")
#: TeX's horizontal spaces, as the lecture writes them between two formulas on one line
_SPACES = ((r"\qquad", "\u2003\u2003"), (r"\quad", "\u2003"))
#: A link that stays in the course: ``#anchor`` or a relative path (no scheme, no leading ``/``,
#: so no ``//host``; ASCII only, no backslash, which browsers read as ``/``).
_LOCAL_LINK = re.compile(r"#[\w.-]*|[\w.-][\w./-]*(?:#[\w.-]*)?", re.ASCII)


def formula_to_html(text: str) -> str:
    """One formula (without the ``$`` signs) as escaped HTML with <sub>/<sup>.

    >>> formula_to_html("(r·v)^h, E_{s,i}")
    '(r·v)<sup>h</sup>, E<sub>s,i</sub>'
    >>> formula_to_html(r"a = π \\qquad b")
    'a = π \\u2003\\u2003 b'
    """
    out = html.escape(text, quote=False)
    for tex, space in _SPACES:
        out = out.replace(tex, space)

    def group(m: re.Match[str]) -> str:
        g = m.group(1)
        return g[1:-1] if g[0] == "{" else g

    out = _SUP.sub(lambda m: f"<sup>{group(m)}</sup>", out)
    return _SUB.sub(lambda m: f"<sub>{group(m)}</sub>", out)


# --- rendering: formulas, heading levels shifted for embedding, links kept inside the course ---

_Env = MutableMapping[str, Any]


def _render_formula_inline(self: RendererHTML, tokens: Sequence[Token], idx: int, options: Any,
                           env: _Env) -> str:
    return f'<span class="formula">{formula_to_html(tokens[idx].content.strip())}</span>'


def _render_formula_block(self: RendererHTML, tokens: Sequence[Token], idx: int, options: Any,
                          env: _Env) -> str:
    return f'<div class="formula display">{formula_to_html(tokens[idx].content.strip())}</div>\n'


def _render_heading(self: RendererHTML, tokens: Sequence[Token], idx: int, options: Any,
                    env: _Env) -> str:
    """``<hN>`` with N shifted by ``env["heading_offset"]`` (at most 6)."""
    level = min(int(tokens[idx].tag[1:]) + env.get("heading_offset", 0), 6)
    return f"<h{level}>" if tokens[idx].nesting == 1 else f"</h{level}>\n"


def _render_link_open(self: RendererHTML, tokens: Sequence[Token], idx: int, options: Any,
                      env: _Env) -> str:
    """A link inside the course opens ``<a>``; any other leaves its label as text (see link_close)."""
    href = str(tokens[idx].attrGet("href") or "")
    local = bool(_LOCAL_LINK.fullmatch(href))
    env.setdefault("links", []).append(None if local else href)
    return self.renderToken(tokens, idx, options, env) if local else ""


def _render_link_close(self: RendererHTML, tokens: Sequence[Token], idx: int, options: Any,
                       env: _Env) -> str:
    """``</a>``, or `` (address)`` after the label of a link that leaves the course."""
    href = env["links"].pop()
    if href is None:
        return "</a>"
    return f" ({html.escape(_MD.normalizeLinkText(href), quote=False)})"


def _parser() -> MarkdownIt:
    md = MarkdownIt("commonmark", {"html": False})
    md.disable(["image", "autolink", "html_inline", "html_block"])
    md.validateLink = lambda url: True      # every link parses; _render_link_open decides
    dollarmath_plugin(md, allow_labels=False, allow_blank_lines=False)   # math_inline, math_block
    for name, rule in (("math_inline", _render_formula_inline), ("math_block", _render_formula_block),
                       ("heading_open", _render_heading), ("heading_close", _render_heading),
                       ("link_open", _render_link_open), ("link_close", _render_link_close)):
        md.add_render_rule(name, rule)
    return md


_MD = _parser()


def inline_to_html(text: str) -> str:
    """Inline Markdown (emphasis, strong, code, links, $formulas$) as HTML; the rest escaped.

    >>> inline_to_html("[next](02-diffuse.html), [x](//evil.example/x)")
    '<a href="02-diffuse.html">next</a>, x (//evil.example/x)'
    """
    return _MD.renderInline(text, {})


def markdown_to_html(text: str, *, heading_offset: int = 0) -> str:
    """The lessons' Markdown as HTML (see the module docstring).

    ``heading_offset`` shifts heading levels (1 turns ``#`` into ``<h2>``), for embedding.

    >>> print(markdown_to_html("## Terms\\n\\n- $E_a$ ambient\\n- $E_d$ diffuse"))
    <h2>Terms</h2>
    <ul>
    <li><span class="formula">E<sub>a</sub></span> ambient</li>
    <li><span class="formula">E<sub>d</sub></span> diffuse</li>
    </ul>
    """
    return _MD.render(text, {"heading_offset": heading_offset}).rstrip("\n")


def markdown_to_text(text: str) -> str:
    """Inline Markdown with its markup removed (for terminals: ``explorer lessons list``).

    >>> markdown_to_text("*Raise* $k_d$ in [the diffuse lesson](02-diffuse.html) &amp; `look`")
    'Raise k_d in the diffuse lesson & look'
    """
    parts = []
    for token in _MD.parseInline(text, {})[0].children or []:
        if token.type in ("text", "code_inline", "math_inline"):
            parts.append(token.content)
        elif token.type in ("softbreak", "hardbreak"):
            parts.append("\n")
    return "".join(parts)
