"""Rendering by direct evaluation of the BRDF model (the reference of the profiles path).

Rendered XYZ = cos(theta_i) x pi f_r on the Y = 1 scale (GUIDE.md; seed 5.3, Fig. 5.2):
:func:`render_model`, the block renderer :class:`ModelRenderer`, :func:`direction_vector`.
"""

from __future__ import annotations

import numpy as np


def direction_vector(zenith: float, azimuth: float) -> np.ndarray:
    """Unit vector of a direction (degrees): ``(sin z cos a, sin z sin a, cos z)``.

    Azimuth runs from +x (image right) towards +y (image up), as in
    :func:`appear_cli.brdf.geometry.vectors_3d`; a light at azimuth 180 and a view at
    azimuth 0 are the in-plane geometry of the flat workflow (incidence tI, view tR).

    Parameters
    ----------
    zenith : float
        Zenith angle, degrees.
    azimuth : float
        Azimuth angle, degrees.

    Returns
    -------
    ndarray, shape (3,)
    """
    z, a = np.radians(zenith), np.radians(azimuth)
    return np.array([np.sin(z) * np.cos(a), np.sin(z) * np.sin(a), np.cos(z)])


def render_model(model, params, normals, light, view, white) -> np.ndarray:
    """Rendered XYZ (Y = 1 scale) by direct evaluation of the BRDF model (the reference).

    ``XYZ_c = (N.L) * rf_c(params, L, V, N)``: the reflectance factor ``pi f_r`` (with the
    light's white on the specular term, GUIDE.md) times the irradiance of a unit light,
    ``cos theta_i`` (GUIDE.md: a soft proof multiplies the BRDF by E cos theta_i). Shadowed
    pixels (N.L <= 0 or N.V <= 0) are black.

    Parameters
    ----------
    model : BRDFModel
        The BRDF model (:mod:`appear_cli.brdf.models`).
    params : array_like, shape (..., P)
        The model's parameters per pixel.
    normals : array_like, shape (..., 3)
        Unit surface normals.
    light, view : tuple of float
        ``(zenith, azimuth)``, degrees (:func:`direction_vector`).
    white : array_like, shape (3,)
        The light's white, XYZ on the Y = 1 scale.

    Returns
    -------
    ndarray, shape (..., 3)
        XYZ, Y = 1 scale.
    """
    L = direction_vector(*light)
    V = direction_vector(*view)
    N = np.asarray(normals, dtype=np.float64)
    rf = model.evaluate(np.asarray(params, dtype=np.float64), L, V, N, white)
    cos_i = np.maximum(N @ L, 0.0)
    return rf * cos_i[..., None]


class ModelRenderer:
    """Render blocks by evaluating the BRDF model in Python (:func:`render_model`).

    Parameters
    ----------
    model : BRDFModel
        The BRDF model.
    white : array_like, shape (3,)
        The light's white, XYZ on the Y = 1 scale.
    """

    engine = "model"

    def __init__(self, model, white):
        self.model = model
        self.white = np.asarray(white, dtype=float)

    def __call__(self, params, normals, light, view):
        return render_model(self.model, params, normals, light, view, self.white)


def get_model_of(fit: dict):
    """The BRDF model named by a fit file.

    Parameters
    ----------
    fit : dict
        A parsed fit file (its ``model`` key).

    Returns
    -------
    BRDFModel
    """
    from appear_cli.brdf.models import get_model

    return get_model(fit["model"])
