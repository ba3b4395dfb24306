"""The damping matrix D = Σ c g gᵀ of the IMEX step (kernels), built in the same walk as the
forces: :func:`headneck.mechanics.elements.element_forces` and
:func:`headneck.mechanics.facets.facet_forces` take the IMEX scratch ``I`` (and the first free
segment ``rb``) and then add each element's and contact's c g gᵀ into ``I.D``
(:func:`headneck.mechanics.integrators.damping_matrix` defines D; its path walk is the force
walk's, so a step walks the muscle paths once per stage, not once more for D).

g is gathered per element in ``I.g`` over the segments it touches (``I.touched``, ``I.mark``:
the element or contact, ``it``, that last touched each segment)."""
from __future__ import annotations

from numba import njit


@njit(cache=True, error_model="numpy")
def damping_clear(D, mark) -> None:
    """D = 0, and no segment touched."""
    for i in range(D.shape[0]):
        mark[i // 3] = -1
        for j in range(D.shape[1]):
            D[i, j] = 0.0


@njit(cache=True, error_model="numpy", inline="always")
def g_add(g, touched, mark, it: int, nt: int, sg: int, wx: float, wz: float, wt: float) -> int:
    """g[sg] += (wx, wz, wt) for element/contact ``it`` (its first touch of sg zeroes g[sg]
    and lists sg in touched); returns the count of touched segments."""
    if mark[sg] != it:
        mark[sg], touched[nt], g[sg, 0], g[sg, 1], g[sg, 2] = it, sg, 0.0, 0.0, 0.0
        nt += 1
    g[sg, 0] += wx
    g[sg, 1] += wz
    g[sg, 2] += wt
    return nt


@njit(cache=True, error_model="numpy", inline="always")
def damping_add(D, g, touched, nt: int, rb: int, c: float) -> None:
    """D += c g gᵀ over the nt touched segments: the blocks on and below the diagonal of the rows
    of the free segments (rb .. n − 1; a diagonal block whole, 3 × 3: its upper part is never
    read, and fixed trip counts let the block be unrolled)."""
    if c <= 0.0:
        return
    for a in range(nt):
        sa = touched[a]
        if sa < rb:
            continue
        r = 3 * sa
        c0, c1, c2 = c * g[sa, 0], c * g[sa, 1], c * g[sa, 2]
        for b in range(nt):
            sb = touched[b]
            if sb > sa:
                continue
            q = 3 * sb
            g0, g1, g2 = g[sb, 0], g[sb, 1], g[sb, 2]
            D[r, q] += c0 * g0
            D[r, q + 1] += c0 * g1
            D[r, q + 2] += c0 * g2
            D[r + 1, q] += c1 * g0
            D[r + 1, q + 1] += c1 * g1
            D[r + 1, q + 2] += c1 * g2
            D[r + 2, q] += c2 * g0
            D[r + 2, q + 1] += c2 * g1
            D[r + 2, q + 2] += c2 * g2


@njit(cache=True, error_model="numpy")
def damping_symmetrize(D, f0: int) -> None:
    """D's upper triangle from its lower one, rows and columns f0 .. (the products D v then read
    whole rows, contiguous, in the order the lower-triangle sums took: the same values)."""
    N = D.shape[0]
    for i in range(f0, N):
        for j in range(i + 1, N):
            D[i, j] = D[j, i]
