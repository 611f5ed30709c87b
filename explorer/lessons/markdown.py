"""A tiny Markdown → HTML converter for the subset the lessons use — no dependency, nothing executed.

Block level: ``#``…``####`` headings, paragraphs, ``-``/``*`` and ``1.`` lists (one level),
fenced code blocks (```), ``>`` quotes, and display formulas on a line of their own between
``$$``.  Inline: ``*emphasis*``, ``**strong**``, ```code```, ``[text](url)`` links and formulas
between ``$`` signs.

Formulas use the lecture's plain notation with two conveniences: ``X_ab`` (or ``X_{a,b}``) sets a
subscript and ``x^h`` (or ``x^{...}`` / ``x^(...)``) a superscript, so ``$E_d = I·C_d·k_d·cos α$``
renders as E<sub>d</sub> = I·C<sub>d</sub>·k<sub>d</sub>·cos α.  Everything else is escaped: a
lesson file cannot inject HTML or script into the web page or the handout.

Links stay inside the course: ``[text](#anchor)`` and relative paths (``[text](02-diffuse.html)``)
become links; anything that leaves it -- another host (``//host/…``, ``https:``), another scheme
(``javascript:``, ``data:``, ``file:``), an absolute path -- is written as plain text,
``text (address)``, since the explorer and its handouts work offline and never reach the network.

>>> print(markdown_to_html("Ambient: $E_a = C_d·k_a$, *constant*."))
<p>Ambient: <span class="formula">E<sub>a</sub> = C<sub>d</sub>·k<sub>a</sub></span>, <em>constant</em>.</p>
"""

from __future__ import annotations

import html
import re

_SUB = re.compile(r"_(\{[^{}]*\}|[A-Za-z0-9α-ω]+)")
_SUP = re.compile(r"\^(\{[^{}]*\}|\([^()]*\)|[A-Za-z0-9α-ω.]+)")
_INLINE = re.compile(
    r"(?P<code>`[^`]+`)"
    r"|(?P<formula>\$[^$]+\$)"
    r"|(?P<strong>\*\*(?=\S)(?:[^*]|\*(?!\*))+?(?<=\S)\*\*)"
    r"|(?P<em>\*(?=\S)[^*]+?(?<=\S)\*)"
    r"|(?P<link>\[[^\]]+\]\([^)\s]+\))")
#: A link that stays in the course: ``#anchor`` or a relative path (no scheme, no leading ``/``,
#: so no ``//host``; ASCII only, no backslash, which browsers read as ``/``).
_LOCAL_LINK = re.compile(r"#[\w.-]*|[\w.-][\w./-]*(?:#[\w.-]*)?", re.ASCII)
_LIST_ITEM = re.compile(r"^\s{0,3}(?:[-*]|(\d+)[.)])\s+(.*)$")
_HEADING = re.compile(r"^(#{1,4})\s+(.*?)\s*#*\s*$")


def formula_to_html(text: str) -> str:
    """One formula (without the ``$`` signs) as escaped HTML with <sub>/<sup>.

    >>> formula_to_html("(r·v)^h, E_{s,i}")
    '(r·v)<sup>h</sup>, E<sub>s,i</sub>'
    """
    out = html.escape(text, quote=False)

    def group(m: re.Match[str]) -> str:
        g = m.group(1)
        return g[1:-1] if g[0] == "{" else g

    out = _SUP.sub(lambda m: f"<sup>{group(m)}</sup>", out)
    return _SUB.sub(lambda m: f"<sub>{group(m)}</sub>", out)


def inline_to_html(text: str) -> str:
    """Inline Markdown (emphasis, strong, code, links, $formulas$) as HTML; the rest escaped."""
    parts: list[str] = []
    pos = 0
    for m in _INLINE.finditer(text):
        parts.append(html.escape(text[pos:m.start()], quote=False))
        token = m.group(0)
        if m.lastgroup == "code":
            parts.append(f"<code>{html.escape(token[1:-1], quote=False)}</code>")
        elif m.lastgroup == "formula":
            parts.append(f'<span class="formula">{formula_to_html(token[1:-1])}</span>')
        elif m.lastgroup == "strong":
            parts.append(f"<strong>{inline_to_html(token[2:-2])}</strong>")
        elif m.lastgroup == "em":
            parts.append(f"<em>{inline_to_html(token[1:-1])}</em>")
        else:
            parts.append(_link(*token[1:-1].split("](", 1)))
        pos = m.end()
    parts.append(html.escape(text[pos:], quote=False))
    return "".join(parts)


def _link(label: str, url: str) -> str:
    """A link inside the course, or ``label (url)`` as text for anything that leaves it.

    >>> _link("next", "02-diffuse.html"), _link("x", "//evil.example/x")
    ('<a href="02-diffuse.html">next</a>', 'x (//evil.example/x)')
    """
    if _LOCAL_LINK.fullmatch(url):
        return f'<a href="{html.escape(url)}">{inline_to_html(label)}</a>'
    return f"{inline_to_html(label)} ({html.escape(url, quote=False)})"


def markdown_to_html(text: str, *, heading_offset: int = 0) -> str:
    """Convert the lessons' Markdown subset to HTML (see the module docstring).

    ``heading_offset`` shifts heading levels (1 turns ``#`` into ``<h2>``), for embedding.

    >>> print(markdown_to_html("## Terms\\n\\n- $E_a$ ambient\\n- $E_d$ diffuse"))
    <h2>Terms</h2>
    <ul>
    <li><span class="formula">E<sub>a</sub></span> ambient</li>
    <li><span class="formula">E<sub>d</sub></span> diffuse</li>
    </ul>
    """
    lines = text.replace("\r\n", "\n").split("\n")
    out: list[str] = []
    para: list[str] = []
    i = 0

    def flush() -> None:
        if para:
            out.append("<p>" + inline_to_html(" ".join(s.strip() for s in para)) + "</p>")
            para.clear()

    while i < len(lines):
        line = lines[i]
        stripped = line.strip()
        if not stripped:
            flush()
            i += 1
        elif stripped.startswith("```"):
            flush()
            block, i = _code_block(lines, i)
            out.append(block)
        elif stripped.startswith("$$") and stripped.endswith("$$") and len(stripped) > 4:
            flush()
            out.append(f'<div class="formula display">{formula_to_html(stripped[2:-2].strip())}</div>')
            i += 1
        elif m := _HEADING.match(line):
            flush()
            level = min(len(m.group(1)) + heading_offset, 6)
            out.append(f"<h{level}>{inline_to_html(m.group(2))}</h{level}>")
            i += 1
        elif stripped.startswith(">"):
            flush()
            block, i = _quote_block(lines, i)
            out.append(block)
        elif m := _LIST_ITEM.match(line):
            flush()
            block, i = _list_block(lines, i, ordered=bool(m.group(1)))
            out.append(block)
        else:
            para.append(line)
            i += 1
    flush()
    return "\n".join(out)


def _code_block(lines: list[str], i: int) -> tuple[str, int]:
    """The fenced code block opening at line i, escaped; and the line after its closing fence."""
    j = i + 1
    while j < len(lines) and not lines[j].strip().startswith("```"):
        j += 1
    code = "\n".join(lines[i + 1:j])
    return f"<pre><code>{html.escape(code, quote=False)}</code></pre>", j + 1


def _quote_block(lines: list[str], i: int) -> tuple[str, int]:
    """The block quote starting at line i (its lines converted as Markdown); the line after it."""
    quote = []
    while i < len(lines) and lines[i].strip().startswith(">"):
        quote.append(lines[i].strip()[1:].strip())
        i += 1
    return "<blockquote>" + markdown_to_html("\n".join(quote)) + "</blockquote>", i


def _list_block(lines: list[str], i: int, *, ordered: bool) -> tuple[str, int]:
    """The list starting at line i (items with indented continuation lines); the line after it."""
    tag = "ol" if ordered else "ul"
    items: list[str] = []
    while i < len(lines):
        m = _LIST_ITEM.match(lines[i])
        if m:
            items.append(m.group(2).strip())
        elif lines[i].strip() and lines[i].startswith((" ", "\t")) and items:
            items[-1] += " " + lines[i].strip()          # continuation line
        else:
            break
        i += 1
    return "\n".join([f"<{tag}>", *(f"<li>{inline_to_html(item)}</li>" for item in items), f"</{tag}>"]), i


def markdown_to_text(text: str) -> str:
    """The Markdown with its markup removed (for terminals: ``explorer lessons list``)."""
    text = re.sub(r"\$([^$]+)\$", r"\1", text)
    text = re.sub(r"\*\*([^*]+)\*\*|\*([^*]+)\*", lambda m: m.group(1) or m.group(2), text)
    text = re.sub(r"`([^`]+)`", r"\1", text)
    return re.sub(r"\[([^\]]+)\]\([^)]+\)", r"\1", text)
