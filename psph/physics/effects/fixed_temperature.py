"""Faces held at a fixed temperature (``[effects.fixed_temperature]``): a Dirichlet
condition for the verification cases (the Stefan front, the ``k(T)`` slab).

After every step (and before the first) the particles of the held layers get the state
of their temperature back; the energy that takes goes into the ledger, as absorbed
(heating) or lost (cooling), so the ledger still closes to round-off. ``layers`` holds
that many lattice layers at each named face; with a ``profile`` of ``(z, T)`` points
they take ``T(z)`` from it instead of the face's constant (a band of the exact solution
beyond the face, as the Gaussian pulse's fixed layer: the mirror walls then never see
the held face, whose even images would be an insulated face instead).

A single held layer on a mirrored box face (``top`` or ``bottom``, no profile) is a true
held face: the rows under it see odd images, ``T_j' = 2 T_w - T_j`` about the face
(``physics-next.md`` section 6), not the even ones the mirror gives. Their difference is
the term ``2 sum_j' w_ij' (phi_w - phi_j)`` of each row (``w_ij'`` its scheme's weight of
the image of ``j``, :func:`psph.numerics.face_images.explicit_images`; ``phi`` the conducted
field), added in every rate evaluation by :class:`HeldFaceImages`, whose power is a flux
through the face and goes into the ledger (absorbed, with its sign).
"""

from __future__ import annotations

import math

import numpy as np

from psph.config.effects.fixed_temperature import FixedTemperatureParams
from psph.geometry import labels
from psph.physics.effects.base import Source, Update, register


class HeldFaceImages(Source):
    """The odd images of held box faces, over the even ones the operator folds in (a
    companion of :class:`FixedTemperature`, not a scene's effect)."""

    name = "held_faces"
    ledger = "absorbed"

    def __init__(self, context, rows, columns, weights, conducted_face, folded=True):
        super().__init__(None, context)
        self.rows, self.columns = rows, columns
        self.weights = context.material.diffusivity * weights  # du/dt per unit phi
        self.face = conducted_face  # phi_w of each entry
        self.folded = folded  # the operator holds the even images already (a mirrored face)
        self.n = context.n_owned

    def refresh(self, changed=None):
        """Drop the images of removed particles and those removed rows see."""
        alive = self.context.label != labels.REMOVED
        keep = alive[self.rows] & alive[self.columns]
        if not keep.all():
            self.rows, self.columns = self.rows[keep], self.columns[keep]
            self.weights, self.face = self.weights[keep], self.face[keep]

    def add_rate(self, temperature, t, out) -> float:
        phi = self.context.conducted
        if self.folded:  # odd minus even: 2 w (phi_w - phi_j)
            term = 2.0 * self.weights * (self.face - phi[self.columns])
        else:  # the whole image: w (2 phi_w - phi_j - phi_i)
            term = self.weights * (2.0 * self.face - phi[self.columns] - phi[self.rows])
        rate = np.bincount(self.rows, weights=term, minlength=self.n)
        out += rate
        return float(np.dot(rate, self.context.heat_capacity))


@register
class FixedTemperature(Update):
    name = "fixed_temperature"
    Params = FixedTemperatureParams
    reads = ("temperature",)
    writes = ("temperature",)

    def __init__(self, params, context):
        super().__init__(params, context)
        ctx = context
        n = ctx.n_owned
        nz = ctx.lattice.counts[2]
        rows, targets = [], []
        k = params.layers
        z = ctx.particles.positions[:n, 2]
        faces = ((ctx.ijk[:n, 2] >= nz - k, params.top, 1),
                 (ctx.ijk[:n, 2] < k, params.bottom, -1))
        if params.surface:
            faces = ((ctx.workpiece.held(ctx.ijk[:n], k), params.surface, 0),)
        if params.held_at == "geometry":  # no particle held: the sphere's images hold R
            faces = ((np.zeros(n, dtype=np.bool_), params.surface, 0),)
        sides = []
        for held, temperature, side in faces:
            if temperature:
                sides.append((side, temperature))
                chosen = np.flatnonzero(held)
                if params.profile:
                    zs, ts = np.array(params.profile).T
                    t = np.interp(z[chosen], zs, ts)
                else:
                    t = np.full(chosen.size, temperature)
                sc = ctx.state_change
                rows.append(chosen)
                targets.append(np.array([sc.state_at(x) for x in t]) if sc is not None else t)
        self.rows = np.concatenate(rows)
        self.target = np.concatenate(targets)
        self.images = (self._sphere_images(params.surface) if params.held_at == "geometry"
                       else self._odd_images(sides))

    def companions(self) -> list:
        return [self.images] if self.images is not None else []

    def _odd_images(self, sides):
        """:class:`HeldFaceImages` of the single held layers on mirrored box faces."""
        from psph.numerics.face_images import explicit_images

        ctx = self.context
        p = self.params
        op = ctx.operator
        if op.mirror is None or p.profile or p.surface or p.layers != 1:
            return None
        n = ctx.n_owned
        held = np.zeros(n, dtype=np.bool_)
        held[self.rows] = True
        parts = []
        sc = ctx.state_change
        for side, temperature in sides:
            i, j, w, _, _ = explicit_images(ctx.particles.positions, ctx.particles.volume, n,
                                            op, *op.mirror, axis=2, side=side)
            keep = ~held[i]
            phi = self._conducted(sc.state_at(temperature) if sc is not None else temperature)
            parts.append((i[keep], j[keep], w[keep], np.full(int(keep.sum()), phi)))
        if not parts:
            return None
        i, j, w, phi = (np.concatenate(x) for x in zip(*parts))
        return HeldFaceImages(ctx, i, j, w, phi)

    def _sphere_images(self, temperature):
        """:class:`HeldFaceImages` of a sphere's surface held at its radius: neighbour ``j``
        at depth ``d_j = R - |x_j - c|`` has its odd image ``c + (R + d_j) n_j`` across the
        tangent plane at its foot (``n_j`` the radial direction), carrying
        ``2 T_w - T_j``; the rows are one-sided, so the whole image term is added."""
        from psph.numerics.face_images import image_weights

        ctx = self.context
        op = ctx.operator
        sphere = ctx.workpiece.part.parts[0]
        centre, r = np.asarray(sphere.centre, dtype=np.float64), sphere.radius
        pos = ctx.particles.positions
        rel = pos - centre
        dist = np.sqrt(np.einsum("ij,ij->i", rel, rel))
        depth = r - dist
        radius = 2.0 * op.h
        sources = np.flatnonzero((depth < radius) & (dist > 0.0))
        images = centre + rel[sources] * ((r + depth[sources]) / dist[sources])[:, None]
        rows = depth[: ctx.n_owned] < radius
        i, j, w = image_weights(pos, ctx.particles.volume, ctx.n_owned, op, images, sources,
                                rows, op.mirror)
        sc = ctx.state_change
        phi = self._conducted(sc.state_at(temperature) if sc is not None else temperature)
        return HeldFaceImages(ctx, i, j, w, np.full(i.size, phi), folded=False)

    def _conducted(self, state) -> float:
        """The conducted field at the state ``state``."""
        sc = self.context.state_change
        if sc is None:
            return float(state)
        _, phi = sc.temperature_and_conducted(np.array([state], dtype=np.float64), np.empty(1))
        return float(phi[0])

    def _energy(self, field) -> tuple[float, float]:
        delta = self.context.heat_capacity[self.rows] * (self.target - field[self.rows])
        return float(delta[delta > 0].sum()), float(-delta[delta < 0].sum())

    def initialise(self, field) -> float:
        gain, loss = self._energy(field)
        field[self.rows] = self.target
        return gain - loss

    def local_figures(self, field) -> list:
        return list(self._energy(field))

    def after_step(self, field, t, totals) -> int:
        gain, loss = totals
        ledger = self.context.ledger
        ledger.absorbed += float(gain)
        ledger.lost += float(loss)
        field[self.rows] = self.target
        self.context.halo.update(field)
        return 0
