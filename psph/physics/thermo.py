"""The enthalpy of a material, its temperature, and the Kirchhoff transform.

The state variable of a run with :class:`psph.physics.effects.enthalpy.Enthalpy` is the
specific enthalpy in temperature units, ``u = T_0 + (H(T) - H(T_0)) / c_ref``, with::

    H(T) = integral from T_0 to T of c(s) ds  +  L_f f(T)  +  L_v [T >= T_v]

where ``f`` rises linearly from 0 at the solidus to 1 at the liquidus (a step at
``T_m`` when they coincide) and ``L_v`` is taken at the boiling point ``T_v``. Without
latent heats and with ``c = c_ref``, ``u = T``: the seed's model. Conduction acts on the
Kirchhoff temperature ``theta = T_0 + (1 / k_ref) integral from T_0 to T of k(s) ds``
(``physics-next.md`` section 3), so ``rho c_ref du/dt = k_ref lap(theta) + sources`` is
``rho c(T) dT/dt = div(k(T) grad T)`` exactly, and the Laplacian stays assembled once.

Both ``T(u)`` and ``theta(u)`` are piecewise linear between breakpoints (:class:`Thermo`):
exact for constant properties with latent heats (the breakpoints are the phase limits),
and, with tables, each table interval is cut into :data:`SUBDIVISIONS` pieces (the
enthalpy and the Kirchhoff integral are exact at every breakpoint; between them the
quadratic is replaced by its chord, a relative error below 1e-5).
"""

from __future__ import annotations

import numpy as np
from numba import njit

SUBDIVISIONS = 256
"""Pieces each interval of a property table is cut into."""

BINS = 65536
"""Equal bins in ``u`` of the O(1) lookup (each holds a node or two at most)."""


def _property(table, reference):
    """``(nodes, value(T))`` of a property table (constant beyond its ends), or of the
    constant ``reference``."""
    if not table:
        return np.zeros(0), lambda t: np.full(np.shape(t), reference, dtype=float)
    ts = np.array([p[0] for p in table])
    vs = np.array([p[1] for p in table])
    return ts, lambda t: np.interp(t, ts, vs)


class Thermo:
    """``T(u)``, ``theta(u)`` and ``u(T)`` of a :class:`psph.config.material.Material`.

    ``latent``: count the latent heats; ``tables``: use ``k(T)`` and ``c(T)``.
    """

    def __init__(self, material, latent=True, tables=True):
        m = material
        self.t0 = t0 = m.initial_temperature
        self.c_ref, self.k_ref = m.heat_capacity, m.conductivity
        c_nodes, self.c = _property(m.heat_capacity_table if tables else (), m.heat_capacity)
        k_nodes, self.k = _property(m.conductivity_table if tables else (), m.conductivity)
        self.l_f = m.latent_heat_fusion if latent else 0.0
        self.l_v = m.latent_heat_vaporisation if latent else 0.0
        self.t_s, self.t_l = m.solidus, m.liquidus
        self.t_v = m.boiling_temperature
        top = max([self.t_l, self.t_v, t0 + 1.0, *c_nodes, *k_nodes]) * 1.5
        bottom = min([t0, *c_nodes, *k_nodes]) * 0.5
        nodes = {bottom, t0, self.t_s, self.t_l, top, *c_nodes, *k_nodes}
        if self.t_v:
            nodes.add(self.t_v)
        coarse = np.array(sorted(nodes))
        tabulated = bool(c_nodes.size or k_nodes.size)
        pieces = [np.linspace(a, b, SUBDIVISIONS + 1)[:-1] if tabulated else np.array([a])
                  for a, b in zip(coarse[:-1], coarse[1:])]
        t = np.concatenate([*pieces, coarse[-1:]])
        # exact integrals of the piecewise linear c and k at the breakpoints (trapezoids)
        def integral(f):
            y = f(t)
            cum = np.concatenate([[0.0], np.cumsum(0.5 * (y[1:] + y[:-1]) * np.diff(t))])
            return cum - np.interp(t0, t, cum)

        h = integral(self.c)
        if self.l_f:
            if self.t_l > self.t_s:
                h = h + self.l_f * np.clip((t - self.t_s) / (self.t_l - self.t_s), 0.0, 1.0)
        theta = t0 + integral(self.k) / self.k_ref
        # isothermal steps: a breakpoint pair at one temperature
        u = t0 + h / self.c_ref
        steps = []
        if self.l_f and self.t_l == self.t_s:
            steps.append((self.t_s, self.l_f))
        if self.l_v and self.t_v:
            steps.append((self.t_v, self.l_v))
        for t_step, latent_heat in steps:
            k = int(np.searchsorted(t, t_step))  # t[k] == t_step (a node)
            t = np.insert(t, k, t_step)
            theta = np.insert(theta, k, theta[k])
            u = np.insert(u, k + 1, u[k])
            u[k + 1:] += latent_heat / self.c_ref
        self.u_nodes, self.t_nodes, self.theta_nodes = u, t, theta
        # an O(1) lookup: the node at or below the start of each of BINS equal bins in u
        self._u0 = float(u[0])
        self._inv_du = BINS / float(u[-1] - u[0])
        starts = u[0] + np.arange(BINS) / self._inv_du
        self._bins = np.clip(np.searchsorted(u, starts, side="right") - 1, 0, u.size - 2)

    # --- the maps ----------------------------------------------------------------------
    def temperature(self, u, out):
        """``T(u)`` into ``out``."""
        _evaluate(u, self.u_nodes, self.t_nodes, self._bins, self._u0, self._inv_du, out)
        return out

    def temperature_and_kirchhoff(self, u, out_t, out_theta):
        """``T(u)`` and ``theta(u)`` in one pass."""
        _evaluate2(u, self.u_nodes, self.t_nodes, self.theta_nodes, self._bins, self._u0,
                   self._inv_du, out_t, out_theta)
        return out_t, out_theta

    def kirchhoff(self, u, out):
        """``theta(u)`` into ``out`` (the field conduction acts on)."""
        _evaluate(u, self.u_nodes, self.theta_nodes, self._bins, self._u0, self._inv_du, out)
        return out

    def state(self, temperature, after_step=False) -> np.ndarray:
        """``u(T)``: the lowest state at that temperature (the start of a plateau), or its
        end with ``after_step`` (all of that plateau's latent heat taken)."""
        t = np.asarray(temperature, dtype=float)
        side = "right" if after_step else "left"
        k = np.clip(np.searchsorted(self.t_nodes, t, side=side), 1, self.t_nodes.size - 1)
        t_a, t_b = self.t_nodes[k - 1], self.t_nodes[k]
        u_a, u_b = self.u_nodes[k - 1], self.u_nodes[k]
        span = np.where(t_b > t_a, t_b - t_a, 1.0)
        return np.where(t_b > t_a, u_a + (t - t_a) * (u_b - u_a) / span,
                        u_b if after_step else u_a)

    def liquid_fraction(self, u) -> np.ndarray:
        """The melted fraction of each state, 0 to 1 (with ``L_f``; else T above T_m)."""
        u = np.asarray(u, dtype=float)
        lo, hi = float(self.state(self.t_s)), float(self.state(self.t_l, after_step=True))
        if hi <= lo:
            return (u >= lo).astype(float)
        return np.clip((u - lo) / (hi - lo), 0.0, 1.0)

    def max_diffusivity_ratio(self) -> float:
        """``max d theta / d u``: the largest ``(k / k_ref) / (c_eff / c_ref)`` over the
        breakpoints, which scales the reference diffusivity in the stable step."""
        du = np.diff(self.u_nodes)
        slopes = np.diff(self.theta_nodes)[du > 0] / du[du > 0]
        return float(max(1.0, slopes.max()))


@njit(cache=True)
def _segment(x, nodes, bins, u0, inv_du):
    """The segment ``k`` (``nodes[k] <= x < nodes[k + 1]``, clamped to the end segments)
    of ``x``: its bin gives the node at or below the bin's start, a short walk the rest."""
    last_segment = nodes.shape[0] - 2
    b = int((x - u0) * inv_du)
    if b < 0:
        return 0
    if b >= bins.shape[0]:
        return last_segment
    k = bins[b]
    while k < last_segment and nodes[k + 1] <= x:
        k += 1
    return k


@njit(cache=True)
def _evaluate(u, nodes, values, bins, u0, inv_du, out):
    """Piecewise linear ``values(nodes)`` at ``u`` (extrapolated past the ends)."""
    for i in range(u.shape[0]):
        x = u[i]
        k = _segment(x, nodes, bins, u0, inv_du)
        a = nodes[k]
        out[i] = values[k] + (x - a) * (values[k + 1] - values[k]) / (nodes[k + 1] - a)


@njit(cache=True)
def _evaluate2(u, nodes, values, others, bins, u0, inv_du, out, out_other):
    """:func:`_evaluate` of two value tables over the same nodes, in one pass."""
    for i in range(u.shape[0]):
        x = u[i]
        k = _segment(x, nodes, bins, u0, inv_du)
        a = nodes[k]
        f = (x - a) / (nodes[k + 1] - a)
        out[i] = values[k] + f * (values[k + 1] - values[k])
        out_other[i] = others[k] + f * (others[k + 1] - others[k])
