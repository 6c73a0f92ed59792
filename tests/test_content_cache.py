"""Caches keyed on content: equal inputs give the same operators and System (issue 13 item 1)."""

from __future__ import annotations

import numpy as np
import pytest

from optocell import orientation
from optocell import patterns, system as sysmod
from optocell.errors import InputError
from optocell.motor import MotorField, motor_field, uniaxial
from optocell.params import Model
from optocell.system import build_system

H = 2.0


def test_motor_field_equal_by_content():
    pat = patterns.disc(1000.0)
    a, b = motor_field("y", pat), motor_field("y", pat)
    assert a is not b and a == b and hash(a) == hash(b)
    assert motor_field("x", pat) != a
    # same tensors under another label: a different (reported) field
    assert MotorField("y", (uniaxial(90.0).tolist(),)) == a
    assert motor_field(90.0, pat) != a
    assert len({a, b, motor_field("x", pat)}) == 2


def test_second_identical_build_system_is_a_hit():
    pat = patterns.disc(1000.0)
    info0 = sysmod.SYSTEMS.cache_info()
    ops0 = sysmod.OPERATORS.cache_info()
    s1 = build_system(patterns.disc(1000.0), Model(lp=3.75), motor="y")  # the call, default mesh
    info1 = sysmod.SYSTEMS.cache_info()
    s2 = build_system(pat, Model(lp=3.75), motor="y")
    info2 = sysmod.SYSTEMS.cache_info()
    assert s2 is s1
    assert info2.hits == info1.hits + 1 and info2.misses == info1.misses
    assert info1.hits + info1.misses == info0.hits + info0.misses + 1
    # another l_p: new System, same assembled operators (a hit in the operator cache)
    s3 = build_system(pat, Model(lp=5.0), motor="y")
    assert s3 is not s1 and s3.ops is s1.ops
    assert sysmod.OPERATORS.cache_info().hits >= ops0.hits + 2
    assert s1.key == s2.key != s3.key and len(s1.key) == 24


def test_factorizations_and_reduced_model_reused_across_calls():
    from optocell.reduced_cache import reduced_model

    s1 = build_system(patterns.disc(1000.0), Model(lp=4.0), motor="y", mesh_size_um=H)
    rm = reduced_model(s1, False)
    s2 = build_system(patterns.disc(1000.0), Model(lp=4.0), motor="y", mesh_size_um=H)
    assert reduced_model(s2, False) is rm and s2.static_solver is s1.static_solver


def test_pointwise_field_needs_content_key():
    with pytest.raises(InputError, match="content_key"):
        MotorField("f", tensor_func=lambda xy: np.zeros((2, 2, xy.shape[1])))
    f = lambda xy: np.broadcast_to(np.eye(2)[:, :, None], (2, 2, xy.shape[1]))  # noqa: E731
    a = MotorField("iso", tensor_func=f, content_key="identity-v1")
    b = MotorField("iso", tensor_func=lambda xy: f(xy), content_key="identity-v1")
    assert a == b and a.key() == "iso:func:identity-v1"


def test_orientation_field_content_key_follows_the_image():
    from optocell.analysis.samples import stripes_image

    img = stripes_image((41, 41), 30.0, 6.0)
    f1 = orientation.orientation_field(img, 0.5)
    f2 = orientation.orientation_field(img.copy(), 0.5)
    f3 = orientation.orientation_field(stripes_image((41, 41), 60.0, 6.0), 0.5)
    f4 = orientation.orientation_field(img, 0.25)
    assert f1.content_key() == f2.content_key()
    assert len({f1.content_key(), f3.content_key(), f4.content_key()}) == 3
    assert MotorField("actin", tensor_func=f1) == MotorField("actin", tensor_func=f2)
    assert MotorField("actin", tensor_func=f1) != MotorField("actin", tensor_func=f3)
