"""`balance`: the lecture's consistency rule as a slider lock."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import explorer as ex

NAMES = ("ka", "kd", "ks")
coefficient = st.one_of(st.floats(0.0, 1.0),
                        st.sampled_from([0.0, 1.0, 0.5, 0.1, 0.2, 0.3, 1e-300, 1 - 2**-53]),
                        st.integers(0, 1000).map(lambda i: i / 1000))       # what a slider sends
slider = st.integers(0, 1000).map(lambda i: i / 1000)


def as_dict(k):
    return dict(zip(NAMES, k, strict=True))


# --- sum-to-one -------------------------------------------------------------------------------

@pytest.mark.parametrize(("args", "changed", "expected"), [
    # the others share 1 − 0.2 = 0.8 in the proportion 0.6 : 0.6 → 0.4 each
    ((0.2, 0.6, 0.6), "ka", (0.2, 0.4, 0.4)),
    # k_d = 0.5 → 0.5 left for k_a : k_s = 0.1 : 0.3 → 0.125 and 0.375
    ((0.1, 0.5, 0.3), "kd", (0.125, 0.5, 0.375)),
    # the others both zero: they share equally, 0.25 each
    ((0.0, 0.0, 0.5), "ks", (0.25, 0.25, 0.5)),
    # growing: k_s = 0.1 leaves 0.9 for k_a : k_d = 0.1 : 0.2 → 0.3 and 0.6
    ((0.1, 0.2, 0.1), "ks", (0.3, 0.6, 0.1)),
    # the changed one at 1 leaves nothing
    ((0.3, 1.0, 0.3), "kd", (0.0, 1.0, 0.0)),
])
def test_sum_to_one_examples(args, changed, expected):
    assert ex.balance(*args, rule="sum-to-one", changed=changed) == pytest.approx(expected, abs=1e-15)


def test_sum_to_one_is_the_default_rule():
    default = ex.balance(0.2, 0.6, 0.6, changed="ka")
    assert default == ex.balance(0.2, 0.6, 0.6, rule="sum-to-one", changed="ka")


@settings(max_examples=1500, deadline=None)
@given(coefficient, coefficient, coefficient, st.sampled_from(NAMES))
def test_sum_to_one_properties(ka, kd, ks, changed):
    before = as_dict((ka, kd, ks))
    out = ex.balance(ka, kd, ks, rule="sum-to-one", changed=changed)
    after = as_dict(out)
    assert all(isinstance(x, float) and 0.0 <= x <= 1.0 for x in out)
    assert out[0] + out[1] + out[2] == 1.0                          # exactly, left to right
    assert after[changed] == before[changed]                        # the moved slider stays
    a, b = (name for name in NAMES if name != changed)
    rest = 1.0 - before[changed]
    if before[a] + before[b] > 0:                                   # the proportion is kept
        share = before[a] / (before[a] + before[b])
        assert after[a] == pytest.approx(rest * share, abs=1e-12)
    else:                                                           # both zero: equal shares
        assert after[a] == pytest.approx(rest / 2, abs=1e-12)
        assert after[b] == pytest.approx(rest / 2, abs=1e-12)


# --- kd+ks-constant ---------------------------------------------------------------------------

@pytest.mark.parametrize(("args", "changed", "total", "expected"), [
    ((0.1, 0.75, 0.3), "kd", 1.0, (0.1, 0.75, 0.25)),           # k_s = 1 − 0.75
    ((0.1, 0.3, 0.25), "ks", 0.8, (0.1, 0.55, 0.25)),           # k_d = 0.8 − 0.25
    ((0.2, 0.6, 0.3), "kd", None, (0.2, 0.6, 0.2)),             # total defaults to 1 − k_a = 0.8
    ((0.5, 0.9, 0.9), "kd", 1.5, (0.5, 0.9, 0.6)),              # HDR: k_d + k_s = 1.5
    ((0.5, 0.2, 0.9), "kd", 1.5, (0.5, 0.5, 1.0)),              # k_s cannot exceed 1: k_d >= 0.5
    ((0.0, 0.9, 0.0), "kd", 0.6, (0.0, 0.6, 0.0)),              # k_d cannot exceed the total
    ((0.7, 0.2, 0.6), "ka", 1.2, (0.7, 0.3, 0.9)),              # k_a free; k_d : k_s kept at 1 : 3
    ((0.7, 0.0, 0.0), "ka", None, (0.7, 0.15, 0.15)),           # 1 − 0.7 shared equally
    ((0.3, 0.4, 0.5), "ka", 0.9, (0.3, 0.4, 0.5)),              # already at the total: unchanged
])
def test_kd_ks_constant_examples(args, changed, total, expected):
    out = ex.balance(*args, rule="kd+ks-constant", changed=changed, total=total)
    assert out == pytest.approx(expected, abs=1e-15)


@settings(max_examples=1500, deadline=None)
@given(coefficient, coefficient, coefficient, st.sampled_from(NAMES),
       st.one_of(st.none(), st.floats(0.0, 2.0), slider.map(lambda x: 2 * x)))
def test_kd_ks_constant_properties(ka, kd, ks, changed, total):
    before = as_dict((ka, kd, ks))
    out = ex.balance(ka, kd, ks, rule="kd+ks-constant", changed=changed, total=total)
    after = as_dict(out)
    target = 1.0 - ka if total is None else total
    assert all(0.0 <= x <= 1.0 for x in out)
    assert after["ka"] == ka                                         # k_a is free
    assert out[1] + out[2] == target                                # exactly, in floating point
    if changed != "ka":
        low, high = max(0.0, target - 1.0), min(1.0, target)
        kept = min(max(before[changed], low), high)                  # kept, or clamped to what fits
        # ... to the last bit or two: when no value of the other makes the sum exact (a rounding
        # tie, e.g. 0.2 + x == 0.9 has no solution), the changed one moves by an ulp
        assert abs(after[changed] - kept) <= 2 * math.ulp(kept)


def test_changed_moves_only_when_floating_point_leaves_no_choice():
    # 0.2 + 0.7 = 0.8999999999999999 and 0.2 + 0.7000000000000001 = 0.9000000000000001: no k_s
    # makes k_d + k_s == 0.9 with k_d = 0.2 exactly, so k_d becomes 0.20000000000000004
    assert 0.2 + 0.7 != 0.9 and 0.2 + math.nextafter(0.7, 1) != 0.9
    ka, kd, ks = ex.balance(0.1, 0.2, 0.4, rule="kd+ks-constant", changed="kd", total=0.9)
    assert kd + ks == 0.9 and kd == pytest.approx(0.2, abs=1e-16) and ks == pytest.approx(0.7, abs=1e-16)
    # usually it does not need to: 0.75 + 0.25
    assert ex.balance(0.0, 0.75, 0.1, rule="kd+ks-constant", changed="kd", total=1.0) == (0.0, 0.75, 0.25)


def test_moving_kd_moves_ks_the_other_way():
    ka, kd, ks = 0.1, 0.5, 0.4
    for new_kd in [0.6, 0.7, 0.2, 0.9, 0.0]:
        ka, kd, ks = ex.balance(ka, new_kd, ks, rule="kd+ks-constant", changed="kd", total=0.9)
        assert kd == pytest.approx(new_kd, abs=1e-16) and kd + ks == 0.9
        assert ks == pytest.approx(0.9 - new_kd, abs=1e-15)


# --- refused input ----------------------------------------------------------------------------

@pytest.mark.parametrize(("kwargs", "words"), [
    ({"rule": "sum-to-two"}, ["rule", "'sum-to-one', 'kd+ks-constant'"]),
    ({"changed": "h"}, ["changed", "'ka', 'kd', 'ks'"]),
    ({"rule": "kd+ks-constant", "total": 2.5}, ["total", "[0, 2]"]),
    ({"rule": "kd+ks-constant", "total": -0.1}, ["total", "[0, 2]"]),
    ({"ka": 1.5}, ["ka", "[0, 1]"]),
    ({"kd": -0.2}, ["kd", "[0, 1]"]),
    ({"ks": float("nan")}, ["ks", "[0, 1]"]),
    ({"ks": None}, ["ks", "number"]),
])
def test_refused_input(kwargs, words):
    args = {"ka": 0.1, "kd": 0.6, "ks": 0.3, **kwargs}
    with pytest.raises(ValueError) as info:
        ex.balance(args.pop("ka"), args.pop("kd"), args.pop("ks"), **args)
    for word in words:
        assert word in str(info.value)
