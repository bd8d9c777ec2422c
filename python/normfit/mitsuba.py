"""normfit's lobe as a Mitsuba 3 BSDF plugin (``mitsuba`` is an optional dependency, imported here only).

    import mitsuba as mi
    mi.set_variant("scalar_rgb")
    import normfit.mitsuba
    normfit.mitsuba.register()
    bsdf = mi.load_dict({"type": "normfit", "n": 50, "k": 3, "Q": 0.5, "use": "phong"})

Parameters of the plugin ``normfit``:

* ``n``, ``k``, ``Q``: the material (``n > 0``, ``k > 0``, ``0 < Q < 1``);
* ``use``: ``phong`` (f = coef F(angle(r, o)), r the mirror direction of the incoming one) or
  ``microfacet`` (f = D / (4 cos_i cos_o), D = coef F(theta_h), G = F = 1);
* ``coef``: ``exact`` (the default) or the path of a fit record, whose coefficient (inside its
  domain only) scales the BSDF's value;
* ``reflectance``: a float (default 1) or a texture, multiplying the value;
* ``lobe``: ``angle`` (the default: the paper's ``cos^k(a x)``) or ``blinn-phong`` (``cos^n(x)``
  with its exact normalization, for the paper's side-by-side comparison).

``sample``, ``eval``, ``pdf`` and ``eval_pdf`` call normfit's exact sampler
(:class:`normfit.Sampler`). The sampling density always carries its own exact normalization;
``coef`` scales only the BSDF's value, so a fitted coefficient shows as albedo error in a
white furnace, never as bias in the estimator. The plugin computes per call in Python: it is
meant for Mitsuba's scalar variants (``scalar_rgb``), as a referee and a reference client.
"""
import math

from ._sampling import Sampler, fit_coef

__all__ = ["register"]

_REGISTERED = set()


def _props_value(props, name, default):
    return props.get(name, default) if name in props else default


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
            self.n = float(_props_value(props, "n", 50.0))
            self.k = float(_props_value(props, "k", 3.0))
            self.q = float(_props_value(props, "Q", 0.5))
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
            self.reflectance = _props_value(props, "reflectance", 1.0)
            flags = mi.BSDFFlags.GlossyReflection | mi.BSDFFlags.FrontSide
            self.m_flags = flags
            self.m_components = [flags]

        # The lobe and its density, in cos(theta) from the lobe's axis.
        def _lobe(self, c):
            if self.lobe == "blinn-phong":
                return c ** self.n if c > 0.0 else 0.0
            return self.sampler.eval(c) / self.sampler.coef if c > 0.0 else 0.0

        def _density(self, c):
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
            return mi.Color3f(float(r))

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

        def _eval_pdf(self, si, wo):
            wi = si.wi
            if wi.z <= 0.0 or wo.z <= 0.0:
                return mi.Color3f(0.0), 0.0
            c, factor, jac = self._geometry(wi, wo)
            value = self.value_coef * self._lobe(c) * factor
            return self._refl(si) * value, self._density(c) * jac

        def sample(self, ctx, si, sample1, sample2, active=True):
            bs = mi.BSDFSample3f()
            wi = si.wi
            if wi.z <= 0.0:
                return bs, mi.Color3f(0.0)
            (x, y, z), _ = self._sample_lobe(sample2[0], sample2[1])
            d = mi.Vector3f(x, y, z)
            if self.use == "phong":
                wo = mi.Frame3f(mi.Vector3f(-wi.x, -wi.y, wi.z)).to_world(d)
            else:
                wo = 2.0 * dr.dot(wi, d) * d - wi
            if wo.z <= 0.0:
                return bs, mi.Color3f(0.0)
            value, pdf = self._eval_pdf(si, wo)
            if pdf <= 0.0:
                return bs, mi.Color3f(0.0)
            bs.wo = wo
            bs.pdf = pdf
            bs.eta = 1.0
            bs.sampled_type = mi.UInt32(+mi.BSDFFlags.GlossyReflection)
            bs.sampled_component = 0
            return bs, value / pdf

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
