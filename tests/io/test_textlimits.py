"""Text refused before a parser sees it: too long, a key of too many parts, nested too deeply.

The checks must read strings and comments as tomllib does (dots and brackets inside them count
nothing), must find what is after any string (a scanner that lost its place would let a deep key
through), and must take linear time: shown by 1 MiB of crafted text being refused or passed
without any parser involved, never by a stopwatch.
"""

from __future__ import annotations

import json
import tomllib

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from explorer.io.textlimits import MAX_KEY_PARTS, MAX_NESTING, TextLimitError, check_json, check_toml

MIB = 1 << 20
DEEP = "a" + ".a" * 20 + " = 1\n"                     # a key of 21 parts: always refused


def refused(text: str, **kwargs) -> str:
    with pytest.raises(TextLimitError) as info:
        check_toml(text, "t.toml", **kwargs)
    assert isinstance(info.value, ValueError) and info.value.source == "t.toml"
    assert str(info.value) == f"t.toml: {info.value.reason}"
    return info.value.reason


# --------------------------------------------------------------------------- what is refused

@pytest.mark.parametrize("levels", [MAX_KEY_PARTS + 1, 30_000, 50_000])
def test_a_deep_dotted_key_is_refused_naming_its_depth_and_the_limit(levels):
    reason = refused("a" + ".a" * (levels - 1) + " = 1")
    assert reason == f"a key {levels} levels deep (a.a.a…); a scene file allows at most 8"


def test_keys_up_to_the_limit_pass_and_the_limit_is_small():
    assert MAX_KEY_PARTS == 8 and MAX_NESTING == 8
    check_toml("a" + ".a" * (MAX_KEY_PARTS - 1) + " = 1", "t.toml")
    check_toml("x = " + "[" * MAX_NESTING + "]" * MAX_NESTING, "t.toml")
    assert "nested 9 deep" in refused("x = " + "[" * 9 + "]" * 9)


@pytest.mark.parametrize(("text", "words"), [
    ("[" + ".".join("t" * 12) + "]", "a key 12 levels deep (t.t.t…)"),                 # table header
    ("[[" + ".".join("t" * 12) + "]]", "a key 12 levels deep"),                         # array of tables
    ("x = {" + ".".join("k" * 12) + " = 1}", "a key 12 levels deep (k.k.k…)"),          # inline table
    ('a."b"."c".d.e.f.g.h.i = 1', 'a key 9 levels deep (a."…"."…"…)'),                  # quoted parts
    ("a . b . c . d . e . f . g . h . i = 1", "a key 9 levels deep (a.b.c…)"),          # spaces
    ("x = " + "{a = " * 9, "arrays or tables nested 9 deep"),
    ("x = [{a = [{b = [{c = [{d = [1]}]}]}]}]", "arrays or tables nested 9 deep"),
    ("x = " + "[" * 100_000, "arrays or tables nested 100000 deep"),
])
def test_every_way_to_write_depth_is_counted(text, words):
    assert words in refused(text)


def test_the_size_limit_counts_characters():
    check_toml("#" * 100, "t.toml", max_chars=100)
    assert refused("#" * 101, max_chars=100) == "101 characters long; a scene file allows at most 100"
    with pytest.raises(TextLimitError, match="expected text"):
        check_toml(b"a = 1", "t.toml")                  # bytes are decoded by the caller


def test_the_message_names_the_kind_of_text():
    assert refused(DEEP, what="a lesson's front matter").endswith("a lesson's front matter allows at most 8")


def test_json_nesting_is_refused_before_json_sees_it(monkeypatch):
    monkeypatch.setattr(json, "loads", lambda *a, **k: pytest.fail("json.loads was called"))
    with pytest.raises(TextLimitError) as info:
        check_json("[" * 100_000, "shot.png", what="the render options chunk", max_nesting=1)
    assert str(info.value) == ("shot.png: arrays or objects nested 100000 deep; the render options chunk "
                               "allows at most 1")
    check_json('{"diff": false, "note": "[[[[{{{{\\"[[["}', "shot.png", max_nesting=1)
    with pytest.raises(TextLimitError, match="nested 2 deep"):
        check_json('{"a": {"b": 1}}', "shot.png", max_nesting=1)
    with pytest.raises(TextLimitError, match="characters long"):
        check_json(" " * 5000, "shot.png", max_chars=4096)


# ------------------------------------------------------------- strings and comments count nothing

TRICKY = [                                        # valid TOML lines with dots and brackets inside
    '# a.b.c.d.e.f.g.h.i.j [[[[[[[[[[ {{{{{{{{{{ " \'',
    'x = "a.b.c.d.e.f.g.h.i.j [[[[[[[[[[ {{{{{{{{{{ # \'"',
    "x = 'a.b.c.d.e.f.g.h.i.j [[[[[[[[[[ \\' # \"'",                   # no escapes in literals
    'x = "escaped \\" quote a.b.c.d.e.f.g.h.i.j [[[[[[[[[["',
    'x = "backslash at the end \\\\"',
    'x = """\na.b.c.d.e.f.g.h.i.j\n[[[[[[[[[[\n" "" still inside\n"""',
    'x = """ends with extra quotes a.b.c.d.e.f.g.h.i.j"""""',
    'x = """\\"""still inside a.b.c.d.e.f.g.h.i.j [[[[[[[[["""',
    "x = '''\na.b.c.d.e.f.g.h.i.j\n'' still inside [[[[[[[[[[\n'''",
    "x = '''ends with extra quotes a.b.c.d.e.f.g.h.i.j'''''",
    '"a.b.c.d.e.f.g.h.i.j" = 1',                                      # a quoted key is one part
    "'[[[[[[[[[[.a.b.c.d.e.f.g.h.i'.x = 1",
    '["a.b.c.d.e.f.g.h.i.j"]',
    'x = ""  # empty string, then a comment a.b.c.d.e.f.g.h.i.j',
    "x = 1.5e3\ny = 1979-05-27T07:32:00.999999-07:00\nz = [0.5, 1.5, {w = 2.5}]",
]


@pytest.mark.parametrize("line", TRICKY)
def test_dots_and_brackets_in_strings_and_comments_count_nothing(line):
    tomllib.loads(line)                           # the case is valid TOML ...
    check_toml(line, "t.toml")                    # ... and passes


@pytest.mark.parametrize("line", TRICKY)
def test_after_any_string_a_deep_key_is_still_found(line):
    """The scanner ends each string where tomllib does: what follows is read as TOML again."""
    assert "21 levels deep" in refused(line + "\n" + DEEP)
    assert "nested 9 deep" in refused(line + "\nz = " + "[" * 9 + "]" * 9)


@pytest.mark.parametrize("broken", ['x = "not closed', "x = 'not closed", 'x = "bad \\\nescape"'])
def test_a_string_cut_at_its_line_end_does_not_hide_what_follows(broken):
    assert "21 levels deep" in refused(broken + "\n" + DEEP)


# ---------------------------------------------------------------- 1 MiB of crafted text, no parser

def repeat(unit: str, size: int = MIB) -> str:
    return (unit * (size // len(unit) + 1))[:size]


HOSTILE = {                        # 1 MiB each, refused before any parser
    "dotted key": "a" + repeat(".a", MIB - 1),
    "dots": repeat("."),
    "quoted parts": repeat('a."b".'),
    "open brackets": repeat("["),
    "open braces": repeat("{"),
    "brackets after strings": repeat('"[" ['),
}
HARMLESS = {                       # 1 MiB each, passed (tomllib may still refuse them)
    "balanced pairs": repeat("[]"),
    "closing brackets": repeat("]"),
    "quotes": repeat('"'),
    "triple quotes": repeat('"""'),
    "backslashes in a string": '"' + repeat("\\", MIB - 1),
    "comment of dots": "#" + repeat(".", MIB - 1),
    "keys of 8 parts": repeat("a.a.a.a.a.a.a.a = 1\n"),
    "floats": repeat("x = 1.5\n"),
}


@pytest.fixture
def no_parser(monkeypatch):
    monkeypatch.setattr(tomllib, "loads", lambda *a, **k: pytest.fail("tomllib.loads was called"))


@pytest.mark.parametrize("name", HOSTILE)
def test_a_mebibyte_of_hostile_text_is_refused_by_the_checks_alone(name, no_parser):
    reason = refused(HOSTILE[name], max_chars=MIB)
    assert "levels deep" in reason or "nested" in reason


@pytest.mark.parametrize("name", HARMLESS)
def test_a_mebibyte_of_flat_text_passes(name, no_parser):
    check_toml(HARMLESS[name], "t.toml", max_chars=MIB)


def test_the_key_pattern_does_not_backtrack():
    """Chains of 7 dots separated by long runs: each character is looked at a bounded number of
    times (possessive quantifiers), so this 1 MiB passes like any other."""
    check_toml(repeat(("." + "a" * 5000) * 7 + " = 1\n"), "t.toml", max_chars=MIB)


# ------------------------------------------------------------------------ agreement with tomllib

keys = st.from_regex(r"[a-z]{1,3}", fullmatch=True) | st.sampled_from(['"a.b"', "'[x]'", '"#"'])
values = st.recursive(
    st.integers(-5, 5) | st.floats(-10, 10, allow_nan=False).map(repr) | st.sampled_from(
        ['"a.b[c]"', "'x.y{z}'", '"""m.n\n[o]"""', "true"]),
    lambda inner: st.lists(inner, max_size=3).map(lambda v: "[" + ", ".join(map(str, v)) + "]"),
    max_leaves=12)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.lists(keys, min_size=1, max_size=10), values), min_size=1, max_size=6))
def test_the_checks_agree_with_what_tomllib_builds(entries):
    """For valid TOML: refused for a key exactly when some key has more than 8 parts."""
    text = "".join(f"k{i}.{'.'.join(parts)} = {value}\n" for i, (parts, value) in enumerate(entries))
    try:
        tomllib.loads(text)
    except tomllib.TOMLDecodeError:
        return                                    # e.g. a key defined twice: not a case here
    deepest = max(len(parts) + 1 for parts, _ in entries)
    try:
        check_toml(text, "t.toml")
    except TextLimitError as exc:
        assert deepest > MAX_KEY_PARTS or "nested" in exc.reason
    else:
        assert deepest <= MAX_KEY_PARTS


