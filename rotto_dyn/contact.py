"""The shape of a contact model: what a ground does to a model's feet.

A contact model is a mode's external forces (:class:`rotto_dyn.hybrid.Mode`'s
``external``) that can say more than its forces: the energy its springs store, and the
derivatives of its generalized forces, which an implicit integrator's Newton iteration
uses (:func:`rotto_dyn.hybrid.flow_jacobian`). In the manner of crocoddyl's
``ContactModelAbstract``: ``__call__`` is its ``calc``, :meth:`ContactModel.derivatives`
its ``calcDiff``. The planar ground (:class:`rotto_dyn.compliant.CompliantGround`) and the
3-D soles (:class:`rotto_dyn.contact3d.SoleContact`) are contact models; a new one is a
subclass that fills :meth:`__call__` and :meth:`elastic_energy`, and :meth:`derivatives`
where it knows them (by default they are differenced).
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from rotto_dyn.multibody import Array, MultiBody

#: relative step of the forward differences of :meth:`ContactModel.derivatives` (the
#: square root of the double's precision, as scipy's differences of a flow)
FD_STEP = 1.5e-8


class ContactModel(ABC):
    """Generalized forces of a ground on ``body`` (module docstring)."""

    body: MultiBody

    @abstractmethod
    def __call__(self, t: float, q: Array, v: Array) -> Array:
        """The ground's generalized forces [N, N m] at ``(t, q, v)``, shape ``(nv,)``."""

    @abstractmethod
    def elastic_energy(self, q: Array) -> float:
        """The energy the ground's springs store at ``q`` [J] (0 for a ground without)."""

    def derivatives(self, t: float, q: Array, v: Array) -> tuple[Array, Array]:
        """``d tau / d q`` and ``d tau / d v`` of :meth:`__call__`, each ``(nv, nv)``; by
        forward differences here (``nq == nv`` models, as the hybrid simulator's)."""
        q, v = np.asarray(q, float), np.asarray(v, float)
        tau0 = self(t, q, v)
        nv = tau0.size
        dq, dv = np.zeros((nv, nv)), np.zeros((nv, nv))
        for j in range(nv):
            for x, out in ((q, dq), (v, dv)):
                h = FD_STEP * max(1.0, abs(float(x[j])))
                moved = x.copy()
                moved[j] += h
                args = (moved, v) if x is q else (q, moved)
                out[:, j] = (self(t, *args) - tau0) / h
        return dq, dv
