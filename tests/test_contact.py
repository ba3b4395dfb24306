"""The contact law (headneck.mechanics.facets, docs/model.md section 4): the paper's penetration where one
end point qualifies, a force continuous in the state through every switching point, and the
pedicle stiffness against an independent Castigliano computation."""
import math

import numpy as np
import pytest
from scipy.integrate import quad

from headneck.mechanics.dynamics import make_scratch
from headneck.mechanics.facets import NORM_P, facet_forces, pair_contact
from headneck.mechanics.model import pedicle_stiffness
from headneck.points import segment_trig

MM = 1e-3


def _toy(model, k=1.0e6, upper=((-5 * MM, 1 * MM), (5 * MM, 1 * MM)),
         lower=((-5 * MM, 0.0), (5 * MM, 0.0))):
    """The default model's arrays with one contact pair: upper surface on segment 1, lower on
    segment 0, both given relative to their segment's CG (both CGs at the origin at rest)."""
    A = model.arrays._replace(fc_seg=np.array([[1, 0]], dtype=np.int64),
                              fc_up=np.array([np.ravel(upper)]), fc_lo=np.array([np.ravel(lower)]),
                              fc_k=np.array([k]), fc_side=np.array([[1.0, -1.0]]))
    return A, make_scratch(A, 1)


def _Q(model, A, S, x, z, th):
    """Generalised forces on segments 0 and 1 (6 values) with segment 1 at (x, z, th)."""
    n = model.n_segments
    y = np.zeros(6 * n)
    y[3:6] = x, z, th
    cs = segment_trig(y, n)
    S.Q[:] = 0.0
    facet_forces(y, n, A, cs, S.Q, S.fc_force, S.fc_depth, S.fc_app, S.cand)
    return S.Q[:6].copy(), float(S.fc_depth[0])


def test_paper_penetration_in_the_crossing_case():
    """Surfaces crossing at an angle, one penetrating end point over the other surface: δ is
    that end point's perpendicular distance to the other surface (Eq. 13 with Fig. 5)."""
    cand = np.zeros((4, 5))
    # lower: z = 0 from x = -5 to 5 mm; upper tilted, its right end 0.4 mm below the lower line
    a1, a2 = (-4 * MM, 1.6 * MM), (3 * MM, -0.4 * MM)
    d = pair_contact(*a1, *a2, -5 * MM, 0.0, 5 * MM, 0.0, 1.0, -1.0, cand)
    assert d == pytest.approx(0.4 * MM, rel=1e-12)
    # the lower surface's end points lie on the rest side of the upper line (no second candidate)
    assert cand[2, 0] == 0.0 and cand[3, 0] == 0.0


def test_parallel_surfaces_that_passed_into_each_other():
    """Parallel surfaces 0.3 mm into each other (no intersection, which the paper's criterion
    misses): the two qualifying end points (one per surface) have the same depth, and the
    smooth maximum of two equal depths is 2^(1/p) of it."""
    cand = np.zeros((4, 5))
    d = pair_contact(-3 * MM, -0.3 * MM, 7 * MM, -0.3 * MM, -5 * MM, 0.0, 5 * MM, 0.0, 1.0, -1.0, cand)
    assert d == pytest.approx(0.3 * MM * 2 ** (1 / NORM_P), rel=1e-12)
    assert np.count_nonzero(cand[:, 0]) == 2


PATHS = {
    # name: (x(s), z(s), theta(s)) of segment 1 for s in [0, 1]
    "approach and pass through, parallel": (lambda s: 0.0, lambda s: -3 * MM * s, lambda s: 0.0),
    "slide across at depth, tilted (span edges, closest end switches)":
        (lambda s: -14 * MM + 28 * MM * s, lambda s: -1.2 * MM, lambda s: math.radians(8)),
    "rotate about the lower surface (crossing, ends switch)":
        (lambda s: 0.0, lambda s: -1.05 * MM, lambda s: math.radians(-30 + 60 * s)),
    "tilted slide off the far end at depth":
        (lambda s: 2 * MM + 12 * MM * s, lambda s: -1.5 * MM, lambda s: math.radians(-3)),
}


@pytest.mark.parametrize("path", list(PATHS))
def test_contact_force_is_continuous_through_every_switching_point(model, path):
    """Sweep segment 1 along a path that crosses the law's switching points; a jump in the
    generalised forces would not shrink when the sweep is refined, a continuous force's largest
    step between neighbours shrinks in proportion to the spacing."""
    fx, fz, ft = PATHS[path]
    A, S = _toy(model)

    def largest_step(N):
        Qs = np.array([_Q(model, A, S, fx(s), fz(s), ft(s))[0] for s in np.linspace(0, 1, N)])
        scale = np.abs(Qs).max(axis=0)
        scale[scale == 0] = 1.0
        return (np.abs(np.diff(Qs, axis=0)) / scale).max(), np.abs(Qs[:, :3]).max()

    coarse, peak = largest_step(401)
    fine, _ = largest_step(3201)
    assert peak > 50.0, "the path must bring the surfaces into contact"
    assert fine < 0.2 * coarse, (coarse, fine)      # 8x finer: a jump would stay the same
    assert fine < 0.05, fine


def test_contact_pair_conserves_momentum(model):
    """Equal and opposite forces on one line: the total force and the total moment about the
    origin of the two segments' contact loads vanish in every configuration of a sweep."""
    A, S = _toy(model)
    for s in np.linspace(0, 1, 101):
        x, z, th = (f(s) for f in PATHS["rotate about the lower surface (crossing, ends switch)"])
        Q, _ = _Q(model, A, S, x, z, th)
        assert abs(Q[0] + Q[3]) < 1e-9 and abs(Q[1] + Q[4]) < 1e-9
        # segment 1's CG is at (x, z): moment about the origin = torque + r x F
        m_origin = Q[2] + Q[5] + (z * Q[3] - x * Q[4])
        assert abs(m_origin) < 1e-9


def test_pedicle_stiffness_matches_castigliano_numerically():
    """K_eff = 1 / (c1 + c2) (docs/model.md section 4) against Castigliano done numerically: the
    strain energy of each cantilever bar (axial F cos α, bending moment F sin α · x) integrated
    with quad, differentiated in F by central differences, the two bars in series."""
    L1, d1, L2, d2, alpha, E = 8e-3, 6e-3, 6e-3, 5e-3, math.radians(40), 17e9

    def energy(F, L, d):
        A, I = math.pi * d * d / 4, math.pi * d ** 4 / 64
        axial = (F * math.cos(alpha)) ** 2 * L / (2 * E * A)
        bend = quad(lambda x: (F * math.sin(alpha) * x) ** 2 / (2 * E * I), 0.0, L)[0]
        return axial + bend

    F, h = 100.0, 1e-3
    delta = sum((energy(F + h, L, d) - energy(F - h, L, d)) / (2 * h) for L, d in ((L1, d1), (L2, d2)))
    assert pedicle_stiffness(L1, d1, L2, d2, alpha, E) == pytest.approx(F / delta, rel=1e-7)


def test_contact_force_is_k_times_penetration(model):
    """Eq. 13 with the series pedicle stiffness: F = K_eff δ (δ the full penetration) with one
    end point in contact; the reported force is the resultant on the upper segment."""
    long_lower = ((-12 * MM, 0.0), (12 * MM, 0.0))
    A, S = _toy(model, k=2.5e6, lower=long_lower)
    th = math.radians(10)                     # upper surface tilted: only its right end dips in
    Q, d = _Q(model, A, S, 0.0, 5 * MM * math.sin(th) - 1.0 * MM - 0.3 * MM, th)
    assert np.count_nonzero(S.cand[:, 0]) == 1 and d > 0.1 * MM
    assert S.fc_force[0] == pytest.approx(2.5e6 * d, rel=1e-12)
    A, S = _toy(model, k=2.5e6)
    Q, d = _Q(model, A, S, 0.0, -1.4 * MM, 0.0)   # parallel, fully overlapped: four candidates
    assert d == pytest.approx(0.4 * MM * 4 ** (1 / NORM_P), rel=1e-12)
    assert S.fc_force[0] == pytest.approx(math.hypot(Q[3], Q[4]), rel=1e-12)
    assert Q[4] > 0 and abs(Q[3]) < 1e-9 * Q[4]   # pushes the upper segment straight up
