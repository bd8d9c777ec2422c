"""normfit's lobe as a Mitsuba 3 BSDF plugin (``mitsuba`` is an optional dependency, imported here only).

    import mitsuba as mi
    mi.set_variant("scalar_rgb")
    import normfit.mitsuba
    normfit.mitsuba.register()
    bsdf = mi.load_dict({"type": "normfit", "n": 50, "k": 3, "Q": 0.5, "use": "phong"})

Parameters of the plugin ``normfit``:

* ``n``, ``k``, ``Q``: the material, required (``n > 0``, ``k > 0``, ``0 < Q < 1``, and a
  coefficient an f32 holds: below 3.4e38);
* ``use``: ``phong`` (f = coef F(angle(r, o)), r the mirror direction of the incoming one) or
  ``microfacet`` (f = D / (4 cos_i cos_o), D = coef F(theta_h), G = F = 1);
* ``coef``: ``exact`` (the default) or the path of a fit record, whose coefficient (inside its
  domain only) scales the BSDF's value;
* ``reflectance``: a float in [0, 1] (default 1) or a texture, multiplying the value;
* ``lobe``: ``angle`` (the default: the paper's ``cos^k(a x)``) or ``blinn-phong`` (``cos^n(x)``
  with its exact normalization, for the paper's side-by-side comparison).

``sample``, ``eval``, ``pdf`` and ``eval_pdf`` call normfit's exact sampler
(:class:`normfit.Sampler`). The sampling density always carries its own exact normalization;
``coef`` scales only the BSDF's value, so a fitted coefficient shows as albedo error in a
white furnace, never as bias in the estimator. The plugin computes per call in Python: it is
meant for Mitsuba's scalar variants (``scalar_rgb``), as a referee and a reference client.

It is total over directions: cosines are clamped into [-1, 1] before any power (f32 rounding
can put a dot product of unit vectors above 1), directions below either horizon give zero, and
where a value, a pdf or a weight would not be a finite f32 (a grazing ``cos_i`` of 1e-37 under
``microfacet``) the call gives zero, never an exception, inf or NaN. What it cannot represent
it refuses when the scene loads, naming the parameter.
"""
import math

from ._sampling import Sampler, fit_coef

__all__ = ["register"]

_REGISTERED = set()

# The largest finite f32: Mitsuba's scalar_rgb variant computes in f32.
F32_MAX = 3.4028234663852886e38


def _props_value(props, name, default):
    return props.get(name, default) if name in props else default


def _required(props, name, allowed):
    if name not in props:
        raise ValueError(f"normfit BSDF: missing {name}: allowed {allowed}")
    v = props.get(name)
    try:
        return float(v)
    except (TypeError, ValueError):
        raise ValueError(f"normfit BSDF: invalid {name} = {v!r}: allowed {allowed}") from None


def _clamp(c):
    """A cosine clamped into [-1, 1] (NaN becomes 0)."""
    c = float(c)
    if not c == c:
        return 0.0
    return min(1.0, max(-1.0, c))


def _finite32(x):
    return x == x and abs(x) <= F32_MAX


def register():
    """Registers the BSDF plugin ``normfit`` with Mitsuba's current variant (set one first)."""
    import drjit as dr
    import mitsuba as mi

    variant = mi.variant()
    if variant is None:
        raise RuntimeError("set a Mitsuba variant first, e.g. mi.set_variant('scalar_rgb')")
    if variant in _REGISTERED:
        return
    if not variant.startswith("scalar"):
        raise RuntimeError(
            f"normfit's Mitsuba plugin evaluates per call in Python: use a scalar variant "
            f"(scalar_rgb), not {variant}"
        )

    class NormfitBSDF(mi.BSDF):
        def __init__(self, props):
            mi.BSDF.__init__(self, props)
            self.n = _required(props, "n", "n > 0")
            self.k = _required(props, "k", "k > 0")
            self.q = _required(props, "Q", "0 < Q < 1")
            self.use = str(_props_value(props, "use", "phong"))
            self.lobe = str(_props_value(props, "lobe", "angle"))
            if self.use not in ("phong", "microfacet"):
                raise ValueError(f"normfit BSDF: invalid use = {self.use}: allowed phong or microfacet")
            if self.lobe not in ("angle", "blinn-phong"):
                raise ValueError(f"normfit BSDF: invalid lobe = {self.lobe}: allowed angle or blinn-phong")
            self.sampler = Sampler(self.n, self.k, self.q, self.use)
            coef = str(_props_value(props, "coef", "exact"))
            if self.lobe == "blinn-phong":
                # cos^n(x) per solid angle with cos(theta) weighting: (n + 2) / (2 pi).
                self.norm = (self.n + 2.0) / (2.0 * math.pi)
                self.value_coef = self.norm
            else:
                self.norm = self.sampler.coef
                self.value_coef = self.norm if coef == "exact" else fit_coef(coef, self.n, self.k, self.q)
            if not (_finite32(self.norm) and _finite32(self.value_coef)):
                raise ValueError(
                    f"normfit BSDF: invalid n = {self.n}: its coefficient "
                    f"{max(self.norm, self.value_coef):.6g} is beyond f32 (allowed below 3.4e38)")
            self.reflectance = _props_value(props, "reflectance", 1.0)
            if not isinstance(self.reflectance, mi.Texture):
                try:
                    r = float(self.reflectance)
                except (TypeError, ValueError):
                    r = float("nan")
                if not 0.0 <= r <= 1.0:
                    raise ValueError(f"normfit BSDF: invalid reflectance = {self.reflectance!r}: "
                                     "allowed a float in [0, 1] or a texture")
                self.reflectance = r
            flags = mi.BSDFFlags.GlossyReflection | mi.BSDFFlags.FrontSide
            self.m_flags = flags
            self.m_components = [flags]

        # The lobe and its density, in cos(theta) from the lobe's axis.
        def _lobe(self, c):
            c = _clamp(c)
            if self.lobe == "blinn-phong":
                return c ** self.n if c > 0.0 else 0.0
            return self.sampler.eval(c) / self.sampler.coef if c > 0.0 else 0.0

        def _density(self, c):
            c = _clamp(c)
            if self.lobe == "blinn-phong":
                return self.norm * c ** (self.n + 1.0) if c > 0.0 else 0.0
            return self.sampler.pdf(c)

        def _sample_lobe(self, u1, u2):
            if self.lobe == "blinn-phong":
                c = (1.0 - u1) ** (1.0 / (self.n + 2.0)) if u1 < 1.0 else 0.0
                s = math.sqrt(max(0.0, 1.0 - c * c))
                phi = 2.0 * math.pi * u2
                return (s * math.cos(phi), s * math.sin(phi), c), self._density(c)
            return self.sampler.sample(u1, u2)

        def _refl(self, si):
            r = self.reflectance
            if isinstance(r, mi.Texture):
                return r.eval(si)
            return mi.Color3f(r)

        def _geometry(self, wi, wo):
            """(cos from the lobe's axis, factor: value = coef F * factor, pdf(wo) = density * jac)."""
            cos_i = wi.z
            if self.use == "phong":
                r = mi.Vector3f(-wi.x, -wi.y, wi.z)
                c = dr.dot(r, wo)
                return c, wo.z, 1.0
            h = dr.normalize(wi + wo)
            ih = dr.dot(wi, h)
            # D / (4 cos_i cos_o) * cos_o = D / (4 cos_i); pdf(o) = pdf(h) / (4 |i.h|).
            return h.z, 1.0 / (4.0 * cos_i), (1.0 / (4.0 * abs(ih)) if ih != 0 else 0.0)

        def _scalars(self, si, wo):
            """(value before reflectance, pdf) in f64, both finite f32s, or (0, 0)."""
            wi = si.wi
            if not (wi.z > 0.0 and wo.z > 0.0):
                return 0.0, 0.0
            c, factor, jac = self._geometry(wi, wo)
            value = self.value_coef * self._lobe(c) * float(factor)
            pdf = self._density(c) * float(jac)
            if not (_finite32(value) and _finite32(pdf)):
                return 0.0, 0.0
            return value, pdf

        def _eval_pdf(self, si, wo):
            value, pdf = self._scalars(si, wo)
            return self._refl(si) * value, pdf

        def sample(self, ctx, si, sample1, sample2, active=True):
            bs = mi.BSDFSample3f()
            wi = si.wi
            if wi.z <= 0.0:
                return bs, mi.Color3f(0.0)
            u1, u2 = float(sample2[0]), float(sample2[1])
            if not (0.0 <= u1 < 1.0 and 0.0 <= u2 <= 1.0):
                return bs, mi.Color3f(0.0)
            (x, y, z), _ = self._sample_lobe(u1, u2)
            d = mi.Vector3f(x, y, z)
            if self.use == "phong":
                wo = mi.Frame3f(mi.Vector3f(-wi.x, -wi.y, wi.z)).to_world(d)
            else:
                wo = 2.0 * dr.dot(wi, d) * d - wi
            if wo.z <= 0.0:
                return bs, mi.Color3f(0.0)
            value, pdf = self._scalars(si, wo)
            # The weight in f64: a pdf an f32 holds only as 0 (below 1.4e-45) gives no sample.
            ratio = value / pdf if pdf > 1e-37 else float("inf")
            if not _finite32(ratio):
                return bs, mi.Color3f(0.0)
            weight = self._refl(si) * ratio
            bs.wo = wo
            bs.pdf = pdf
            bs.eta = 1.0
            bs.sampled_type = mi.UInt32(+mi.BSDFFlags.GlossyReflection)
            bs.sampled_component = 0
            return bs, weight

        def eval(self, ctx, si, wo, active=True):
            return self._eval_pdf(si, wo)[0]

        def pdf(self, ctx, si, wo, active=True):
            return self._eval_pdf(si, wo)[1]

        def eval_pdf(self, ctx, si, wo, active=True):
            return self._eval_pdf(si, wo)

        def traverse(self, callback):
            pass

        def parameters_changed(self, keys):
            pass

        def to_string(self):
            return (f"NormfitBSDF[n={self.n}, k={self.k}, Q={self.q}, use={self.use}, "
                    f"lobe={self.lobe}, coef={self.value_coef}]")

    mi.register_bsdf("normfit", lambda props: NormfitBSDF(props))
    _REGISTERED.add(variant)
