"""The lobe's exact importance sampler (``normfit::sampling``), for renderers written in Python.

    s = normfit.Sampler(n=50, k=3, Q=0.5, use="phong")
    d, pdf = s.sample(u1, u2)          # arrays or scalars: directions (..., 3), pdf (...)
    s.pdf(cos_theta), s.eval(cos_theta), s.cdf(theta), s.inverse_cdf(u)

The density is ``p = coef F(theta) cos(theta)`` per solid angle around the lobe's axis (z in the
returned frame): for ``phong`` the axis is the mirror direction of the incoming direction and the
sample is the outgoing direction; for ``microfacet`` the axis is the normal and the sample is the
half vector h (the outgoing direction ``reflect(i, h)`` has density ``pdf / (4 |i.h|)``,
:func:`reflected_pdf`).
"""
import numpy as np

from . import _core


class Sampler:
    """The exact sampler of the material ``(n, k, Q)`` for ``use`` (``phong`` or ``microfacet``)."""

    def __init__(self, n, k, Q, use="phong"):
        try:
            self._s = _core.Sampler(float(n), float(k), float(Q), str(use))
        except (TypeError, ValueError) as e:
            raise ValueError(str(e)) from None
        self.n, self.k, self.Q, self.use = float(n), float(k), float(Q), str(use)

    @property
    def coef(self):
        """The density's normalization: the paper's exact coefficient 1 / (2 pi Int)."""
        return self._s.coef

    @property
    def theta_max(self):
        """min(gran, pi/2): where the lobe ends."""
        return self._s.theta_max

    @property
    def half_vector(self):
        """Whether samples are half vectors (microfacet) rather than outgoing directions."""
        return self._s.half_vector

    def sample(self, u1, u2):
        """Directions ``(..., 3)`` in the lobe's frame and their densities ``(...)`` from
        ``u1, u2`` in [0, 1] (scalars give a 3-tuple and a float)."""
        if np.isscalar(u1) and np.isscalar(u2):
            x, y, z, pdf = self._s.sample(float(u1), float(u2))
            return (x, y, z), pdf
        # np.asarray keeps a 0-d input 0-d (ascontiguousarray would make it 1-d): numpy's
        # convention, an input of shape S gives directions (*S, 3) and densities S.
        a = np.asarray(u1, dtype=np.float64)
        b = np.asarray(u2, dtype=np.float64)
        if a.shape != b.shape:
            raise ValueError("u1 and u2 must have one shape")
        flat = [np.ascontiguousarray(v.ravel()) for v in (a, b)]
        cols = [np.frombuffer(c, dtype=np.float64) for c in self._s.sample_many(*flat)]
        dirs = np.stack(cols[:3], axis=-1).reshape(a.shape + (3,))
        return dirs, cols[3].reshape(a.shape)

    def _map(self, f, x):
        if np.isscalar(x):
            return f(float(x))
        x = np.asarray(x, dtype=np.float64)
        return np.vectorize(f, otypes=[np.float64])(x)

    def pdf(self, cos_theta):
        """The density per solid angle at cos(theta) from the axis (0 outside the cap)."""
        return self._map(self._s.pdf, cos_theta)

    def eval(self, cos_theta):
        """The normalized lobe coef F(theta) at cos(theta)."""
        return self._map(self._s.eval, cos_theta)

    def cdf(self, theta):
        """C(theta) = Int(theta) / Int(theta_max)."""
        return self._map(self._s.cdf, theta)

    def inverse_cdf(self, u):
        """The theta with C(theta) = u (exact at u = 0 and u = 1)."""
        return self._map(self._s.inverse_cdf, u)

    def __repr__(self):
        return f"Sampler(n={self.n!r}, k={self.k!r}, Q={self.Q!r}, use={self.use!r})"


def reflected_pdf(pdf_h, i_dot_h):
    """The density of ``o = reflect(i, h)`` from the half vector's: ``pdf_h / (4 |i.h|)``."""
    d = 4.0 * np.abs(i_dot_h)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(d > 0, np.asarray(pdf_h) / np.where(d > 0, d, 1.0), 0.0)


def fit_coef(path, n, k, Q):
    """A fit record's coefficient at (n, k, Q), inside the fit's domain only (ValueError outside)."""
    return _core.fit_coef(str(path), float(n), float(k), float(Q))
