"""The lobe's sampler from Python, and Mitsuba 3 as its referee and client."""
import math
import os
import subprocess
import sys

import numpy as np
import pytest

import normfit

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))


def run_script(name, *args):
    return subprocess.run([sys.executable, os.path.join(ROOT, "scripts", name), *args],
                          cwd=ROOT, capture_output=True, text=True)


def test_the_sampler_is_exact_at_the_ends_and_vectorized():
    s = normfit.Sampler(50, 3, 0.5, "microfacet")
    assert s.half_vector and s.inverse_cdf(0.0) == 0.0 and s.inverse_cdf(1.0) == s.theta_max
    d, pdf = s.sample(np.array([0.0, 0.5, 1.0]), np.array([0.0, 0.25, 1.0]))
    assert d.shape == (3, 3) and pdf.shape == (3,)
    assert np.allclose(np.sum(d * d, axis=1), 1.0)
    assert pdf[0] == pytest.approx(s.coef) and pdf[2] == 0.0
    assert abs(s.cdf(s.inverse_cdf(0.3)) - 0.3) < 1e-12
    assert s.pdf(d[1, 2]) == pytest.approx(pdf[1], rel=1e-9)
    with pytest.raises(ValueError, match="Q"):
        normfit.Sampler(50, 3, 1.5)
    with pytest.raises(ValueError, match="use"):
        normfit.Sampler(50, 3, 0.5, "blinn-brdf")


def test_an_independent_chi_square_passes_and_its_negative_controls_fail():
    r = run_script("chi2_sampling.py")
    assert r.returncode == 0, r.stderr
    assert '"failures": []' in r.stdout
    assert "negative controls" in r.stderr


def mitsuba():
    import mitsuba as mi
    mi.set_variant("scalar_rgb")
    import normfit.mitsuba
    normfit.mitsuba.register()
    return mi


def test_the_mitsuba_plugin_returns_weights_consistent_with_eval_and_pdf():
    mi = mitsuba()
    import drjit as dr
    for use in ("phong", "microfacet"):
        bsdf = mi.load_dict({"type": "normfit", "n": 50.0, "k": 3.0, "Q": 0.5, "use": use})
        si = dr.zeros(mi.SurfaceInteraction3f)
        wi = mi.Vector3f(0.3, 0.1, 0.0)
        wi.z = math.sqrt(1 - 0.1)
        si.wi = wi
        ctx = mi.BSDFContext()
        checked = 0
        for u in np.linspace(0.05, 0.95, 7):
            bs, weight = bsdf.sample(ctx, si, 0.5, mi.Point2f(float(u), 0.3))
            if bs.pdf <= 0:
                continue
            value, pdf = bsdf.eval_pdf(ctx, si, bs.wo)
            # scalar_rgb stores the sample in f32.
            assert pdf == pytest.approx(bs.pdf, rel=1e-6)
            assert value[0] == pytest.approx(weight[0] * bs.pdf, rel=1e-5)
            assert bsdf.pdf(ctx, si, bs.wo) == pytest.approx(pdf, rel=1e-6)
            checked += 1
        assert checked >= 5, use


def test_the_furnace_render_agrees_with_normfit_furnace():
    r = run_script("furnace_render.py", "--quick")
    assert r.returncode == 0, r.stderr
    assert '"passed": true' in r.stdout


@pytest.mark.parametrize("u1,u2,named", [(float("nan"), 0.5, "u1"), (1.5, 0.5, "u1"),
                                         (-1e-300, 0.5, "u1"), (0.5, float("nan"), "u2"),
                                         (0.5, 2.0, "u2")])
def test_the_sampler_validates_its_random_numbers_as_the_cli_does(u1, u2, named):
    s = normfit.Sampler(50, 3, 0.5)
    with pytest.raises(ValueError, match=rf"invalid {named} = .*: allowed 0 <= u <= 1"):
        s.sample(u1, u2)
    with pytest.raises(ValueError, match=rf"invalid {named}"):
        s.sample(np.array([0.25, u1]), np.array([0.25, u2]))


def test_sample_keeps_numpys_shapes_a_0_d_input_included():
    s = normfit.Sampler(50, 3, 0.5)
    for shape in [(), (1,), (4,), (2, 3)]:
        u = np.full(shape, 0.4)
        d, p = s.sample(u, u)
        assert d.shape == shape + (3,) and np.shape(p) == shape
    d, p = s.sample(0.4, 0.4)
    assert len(d) == 3 and isinstance(p, float)
