"""Ghost-particle halo exchange between slabs.

Each rank sends to each peer the owned particles that lie within the ghost width of
the peer's slab, and receives the peer's into a contiguous block of ghost rows. Ghost
blocks are ordered by peer rank; inside a block they keep the sender's (global-id)
order. The send lists are fixed at setup; :meth:`Halo.update` refreshes the ghost
values of a field in place before every operator application.
"""

from __future__ import annotations

import numpy as np
from numba import njit


class Halo:
    """Fixed send lists and ghost blocks of one rank."""

    def __init__(self, comm, send_index: dict, recv_count: dict, n_owned: int):
        self.comm = comm
        self.peers = sorted(send_index)
        self.send_index = {p: np.ascontiguousarray(send_index[p], dtype=np.int64) for p in self.peers}
        self.recv_count = {p: int(recv_count[p]) for p in self.peers}
        self.n_owned = n_owned
        offsets = np.cumsum([0] + [self.recv_count[p] for p in self.peers])
        self.recv_slice = {
            p: slice(n_owned + int(offsets[k]), n_owned + int(offsets[k + 1]))
            for k, p in enumerate(self.peers)
        }
        self.n_ghost = int(offsets[-1])
        self._send_buffers = {}

    @classmethod
    def build(cls, comm, decomposition, owned_positions, width: float) -> "Halo":
        axis = decomposition.axis
        x = owned_positions[:, axis]
        send_index = {}
        for peer in decomposition.peers(comm.rank, width):
            inside = (x > decomposition.lower[peer] - width) & (x < decomposition.upper[peer] + width)
            send_index[peer] = np.flatnonzero(inside)
        counts_out = {p: np.array([idx.size], dtype=np.int64) for p, idx in send_index.items()}
        counts_in = {p: np.zeros(1, dtype=np.int64) for p in send_index}
        comm.exchange(counts_out, counts_in, tag=11)
        return cls(comm, send_index, {p: int(c[0]) for p, c in counts_in.items()},
                   owned_positions.shape[0])

    def ghosts_of(self, owned_values) -> np.ndarray:
        """Ghost values of a per-particle array given its owned values (setup-time use)."""
        owned_values = np.ascontiguousarray(owned_values)
        out = np.empty((self.n_ghost,) + owned_values.shape[1:], dtype=owned_values.dtype)
        sends = {p: np.ascontiguousarray(owned_values[self.send_index[p]]) for p in self.peers}
        recvs = {p: out[self.recv_slice[p].start - self.n_owned : self.recv_slice[p].stop - self.n_owned]
                 for p in self.peers}
        self.comm.exchange(sends, recvs, tag=12)
        return out

    def update(self, values) -> None:
        """Fill the ghost rows of ``values`` (owned then ghosts, C-contiguous) in place."""
        if not self.peers:
            return
        key = (values.dtype.str, values.shape[1:])
        buffers = self._send_buffers.get(key)
        if buffers is None:
            buffers = {p: np.empty((self.send_index[p].size,) + values.shape[1:], values.dtype)
                       for p in self.peers}
            self._send_buffers[key] = buffers
        for p in self.peers:
            if values.ndim == 1:
                _gather(values, self.send_index[p], buffers[p])
            else:
                np.take(values, self.send_index[p], axis=0, out=buffers[p])
        self.comm.exchange(buffers, {p: values[self.recv_slice[p]] for p in self.peers}, tag=13)

    def swap(self, payloads: dict, tag=15) -> dict:
        """Send each peer its array of ``payloads`` (any length, rows of one shape and
        dtype on every rank) and return the array each peer sent (collective)."""
        if not self.peers:
            return {}
        counts_out = {p: np.array([payloads[p].shape[0]], dtype=np.int64) for p in self.peers}
        counts_in = {p: np.zeros(1, dtype=np.int64) for p in self.peers}
        self.comm.exchange(counts_out, counts_in, tag=tag)
        recvs = {p: np.empty((int(counts_in[p][0]),) + payloads[p].shape[1:], payloads[p].dtype)
                 for p in self.peers}
        self.comm.exchange({p: np.ascontiguousarray(payloads[p]) for p in self.peers}, recvs,
                           tag=tag + 1)
        return recvs

    def accumulate(self, values) -> None:
        """Add the ghost entries of ``values`` into their owners' entries on the ranks that
        own them, then zero the ghosts (the reverse of :meth:`update`; collective)."""
        n = self.n_owned
        if self.peers:
            sends = {p: np.ascontiguousarray(values[self.recv_slice[p]]) for p in self.peers}
            recvs = {p: np.empty(self.send_index[p].size, values.dtype) for p in self.peers}
            self.comm.exchange(sends, recvs, tag=14)
            for p in self.peers:
                np.add.at(values, self.send_index[p], recvs[p])
        values[n:] = 0


@njit(cache=True)
def _gather(values, index, out):
    """``out[:] = values[index]`` (np.take with ``out`` costs 3 ns an element here)."""
    for k in range(index.shape[0]):
        out[k] = values[index[k]]
