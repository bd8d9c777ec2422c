"""The Mitsuba 3 plugin is total over directions and refuses what it cannot represent:
every lobe at the largest accepted n, at grazing, below-horizon and unnormalized directions,
gives finite values or zero, never an exception; a render of the Blinn-Phong lobe at n = 1e10
has no NaN or inf."""
import itertools
import math

import numpy as np
import pytest

mi = pytest.importorskip("mitsuba")


@pytest.fixture(scope="module")
def mitsuba():
    mi.set_variant("scalar_rgb")
    import normfit.mitsuba
    normfit.mitsuba.register()
    return mi


def load(mitsuba, **props):
    return mitsuba.load_dict({"type": "normfit", **props})


def finite(c):
    return all(math.isfinite(float(c[i])) for i in range(3))


def directions(mitsuba):
    """Incoming and outgoing directions Mitsuba can pass: grazing to 1e-37, below the horizon,
    and unit vectors that rounding lengthened (a dot product of them above 1)."""
    out = []
    for z in (1.0, 0.5, 1e-3, 1e-7, 1e-37, 0.0, -1e-7, -0.5):
        s = math.sqrt(max(0.0, 1.0 - z * z))
        for phi in (0.0, 1.3):
            for scale in (1.0, 1.0 + 3e-7):
                out.append(mitsuba.Vector3f(scale * s * math.cos(phi), scale * s * math.sin(phi),
                                            scale * z))
    return out


@pytest.mark.parametrize("lobe,use", list(itertools.product(("angle", "blinn-phong"),
                                                            ("phong", "microfacet"))))
def test_every_lobe_at_the_largest_accepted_n_is_finite_in_every_direction(mitsuba, lobe, use):
    import drjit as dr
    for n in (50.0, 1e10, 1e38):
        bsdf = load(mitsuba, n=n, k=3.0, Q=0.5, use=use, lobe=lobe)
        ctx = mitsuba.BSDFContext()
        dirs = directions(mitsuba)
        for wi in dirs:
            si = dr.zeros(mitsuba.SurfaceInteraction3f)
            si.wi = wi
            # The mirror direction and its rounded neighbours are where c ** n overflowed.
            mirror = mitsuba.Vector3f(-wi.x, -wi.y, wi.z)
            for wo in dirs + [mirror, mitsuba.Vector3f(mirror.x, mirror.y, mirror.z * 1.0000003)]:
                value, pdf = bsdf.eval_pdf(ctx, si, wo)
                assert finite(value) and math.isfinite(float(pdf)), (n, wi, wo)
                assert float(pdf) >= 0.0 and float(value[0]) >= 0.0
                assert finite(bsdf.eval(ctx, si, wo)) and math.isfinite(float(bsdf.pdf(ctx, si, wo)))
            for u1, u2 in ((0.0, 0.0), (0.5, 0.3), (1.0 - 2.0 ** -24, 0.999), (0.999999, 1.0)):
                bs, weight = bsdf.sample(ctx, si, 0.5, mitsuba.Point2f(u1, u2))
                assert finite(weight) and math.isfinite(float(bs.pdf)), (n, wi, u1)


def test_the_blinn_phong_lobe_renders_at_n_1e10_without_nan_or_inf(mitsuba):
    scene = mitsuba.load_dict({
        "type": "scene",
        "integrator": {"type": "path", "max_depth": 3},
        "sensor": {"type": "perspective", "fov": 30,
                   "to_world": mitsuba.ScalarTransform4f().look_at(origin=[0, 0, 3],
                                                                   target=[0, 0, 0], up=[0, 1, 0]),
                   "film": {"type": "hdrfilm", "width": 12, "height": 12},
                   "sampler": {"type": "independent", "sample_count": 4}},
        "emitter": {"type": "constant"},
        "sphere": {"type": "sphere",
                   "bsdf": {"type": "normfit", "n": 1e10, "k": 3.0, "Q": 0.5, "use": "phong",
                            "lobe": "blinn-phong"}},
    })
    img = np.array(mitsuba.render(scene))
    assert img.size and np.all(np.isfinite(img))


@pytest.mark.parametrize("props,named", [
    (dict(k=3.0, Q=0.5), "missing n"),
    (dict(n=50.0, Q=0.5), "missing k"),
    (dict(n=50.0, k=3.0), "missing Q"),
    (dict(n=1e300, k=3.0, Q=0.5), r"invalid n = 1e\+300: its coefficient"),
    (dict(n=50.0, k=3.0, Q=0.5, reflectance=-2.0), "invalid reflectance"),
    (dict(n=50.0, k=3.0, Q=0.5, reflectance=float("nan")), "invalid reflectance"),
    (dict(n=50.0, k=3.0, Q=0.5, reflectance=1e39), "invalid reflectance"),
])
def test_what_the_plugin_cannot_represent_is_refused_naming_the_parameter(mitsuba, props, named):
    with pytest.raises(Exception, match=named):
        load(mitsuba, **props)
