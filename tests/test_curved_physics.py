"""Curved-bridge physics of the paper's Sec. 4 without self-excitations (Table 1 bridge,
one default 27-DOF car at 300 km/h).

Tolerances are derived from mechanisms measured separately in these tests, not tuned:
* the deck's eccentric track (e1, e2, h of Table 1) lets vertical wheel loads twist the deck,
  and the twist moves the rail head laterally; this lateral excitation does not depend on R
  (it is the whole radial response of the straight bridge, ~190 N of tangential force);
* the car body's pivots lie outside the arc through the bogie centres (sagitta l_c^2/2R), which
  preloads the secondary springs into a yaw couple: front and rear wheelsets of a bogie carry
  +-0.6 % of their centrifugal share in opposite directions, summing to zero.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from vbi_exudyn import Scenario, default_car3d, kmh, solve, table1_bridge

RADII = (2500.0, 5000.0, 10000.0, 20000.0)
SPEED = kmh(300)
#: [-] the radial responses are linear in the centrifugal load (prop. 1/R) plus the R-independent
#: torsion-driven part; after removing the latter the dimensionless histories may differ only by
#: the curvature's change of the bridge stiffness (first frequencies change by < 3e-5 between
#: R = 2500 and 20000 m), the vehicle's Omega^2 terms (< 1e-4) and the preload stiffness, which
#: grows with the centrifugal spring forces (prop. 1/R) and so makes the vehicle's lateral
#: stiffness depend on R (measured spread 4.7e-4), and the spring axes turned by the static roll
#: (prop. 1/R, assembly.vehicle.turned_axes_stiffness; with it 9.8e-4): 2e-3 bounds them.
COLLAPSE_TOLERANCE = 2e-3
#: [-] vertical midspan histories for different R, relative to the peak: the out-of-plane
#: frequencies change by < 3e-5, but the overturning moment m v^2 H / R shifts load between the
#: rails and the curved deck couples that torsion into vertical bending (measured 0.3 % at
#: R = 2500 m against 20000 m); 1 % bounds it with margin.
VERTICAL_R_TOLERANCE = 1e-2
#: [-] per-wheelset tangential force over its centrifugal share: static yaw couple of the curve
#: geometry (0.6 %) plus the R-independent torsion-driven excitation (0.6 % of the share at
#: R = 2500 m); 1 % of the share for each, so 2 % in all.
WHEELSET_SHARE_TOLERANCE = 2e-2
#: [-] balanced cant: the dynamic tangential force over the centrifugal share, beyond the straight
#: track's peak.  It is the wheelsets' lateral inertia following the rail's lateral motion
#: (w + y_r r_x), which the rail's torsion interpolation and its end transitions set: measured
#: (R = 2500 m) 544 N = 1.7 % of the share with the C1 rail of assembly/rail.py
#: (TRANSITION_LENGTH 1.5 m; 497 N at 2.5 m, 457 N without end transitions); the linear (C0)
#: torsion stayed below 1 %.  1.5 % beyond the straight peak (150 N) still says "practically
#: zero" against the uncanted 100 %
BALANCED_SHARE_TOLERANCE = 1.5e-2
#: [-] the static lateral resultant of the whole vehicle equals M v^2 / R except that each body's
#: centre of gravity runs on its own radius (the car body shifts outward by ~0.3 m: 1e-4 at
#: R = 2500 m); 5e-4 covers it.
RESULTANT_TOLERANCE = 5e-4


@pytest.fixture(scope="module")
def runs():
    car = default_car3d()
    out = {R: solve(Scenario(bridge=table1_bridge(radius=R), train=car, speed=SPEED))
           for R in RADII}
    out[math.inf] = solve(Scenario(bridge=table1_bridge(radius=math.inf), train=car, speed=SPEED))
    return out


def _on_position_grid(result, values, ref):
    """``values`` of ``result`` resampled at the front-axle deck positions of ``ref``'s samples
    (the deck arc advances at v R / R_t, which differs between radii by ~1e-3)."""
    pos = lambda r: r.scenario.front_start + r.t * r.scenario.speed * r.scenario.deck_arc_ratio  # noqa: E731
    return np.interp(pos(ref), pos(result), values)


def _centrifugal(result) -> float:
    sc = result.scenario
    return sc.train.vehicles[0].total_mass * sc.speed**2 / sc.track_radius


def test_dimensionless_radial_response_collapses_for_all_radii(runs):
    """Fig. 11(e): radial midspan / pseudo-static is one curve for every R."""
    ref = runs[math.inf]
    straight = ref.bridge["radial"][:, 0]
    curves = []
    for R in RADII:
        r = runs[R]
        ps = r.pseudo_static["radial"][:, 0]
        peak = ps[np.argmax(np.abs(ps))]
        assert peak < 0.0  # centrifugal load pushes the deck outward (-Z^t)
        curves.append((_on_position_grid(r, r.bridge["radial"][:, 0], ref) - straight) / peak)
    spread = np.max(np.abs(np.array(curves) - curves[-1]))
    assert spread < COLLAPSE_TOLERANCE, f"dimensionless radial spread {spread:.2e}"
    assert 0.9 < np.max(curves[0]) < 1.2  # a dynamic amplification of order one


def test_vertical_response_does_not_depend_on_radius(runs):
    straight = runs[math.inf]
    ref = straight.bridge["vertical"][:, 0]
    for R in RADII:
        r = runs[R]
        diff = (np.max(np.abs(_on_position_grid(r, r.bridge["vertical"][:, 0], straight) - ref))
                / np.max(np.abs(ref)))
        assert diff < VERTICAL_R_TOLERANCE, f"R = {R}: vertical differs by {diff:.2e}"


@pytest.mark.parametrize("R", RADII)
def test_no_cant_tangential_force_is_the_centrifugal_share(runs, R):
    """No cant, no self-excitations: dimensionless tangential force of each wheelset = 1."""
    r = runs[R]
    total = _centrifugal(r)
    static = r.static_contact_forces[:, 2]
    assert abs(static.sum() / total - 1.0) < RESULTANT_TOLERANCE
    dimless = r.tangential_forces / (total / 4.0)
    # equilibrium on the rigid curve (t = 0) and the whole crossing of the bridge
    assert np.max(np.abs(dimless[0] - 1.0)) < WHEELSET_SHARE_TOLERANCE / 2
    straight = runs[math.inf].tangential_forces
    assert np.max(np.abs(dimless - 1.0)) < (WHEELSET_SHARE_TOLERANCE / 2
                                            + np.max(np.abs(straight)) / (total / 4.0))


@pytest.mark.parametrize("R", [2500.0, 10000.0])
def test_balanced_cant_makes_tangential_force_practically_zero(runs, R):
    car = default_car3d()
    sc = Scenario(bridge=table1_bridge(radius=R, cant="balanced"), train=car, speed=SPEED)
    r = solve(sc)
    share = _centrifugal(r) / 4.0
    assert abs(r.static_contact_forces[:, 2].sum()) < RESULTANT_TOLERANCE * 4 * share
    straight = np.max(np.abs(runs[math.inf].tangential_forces))
    worst = np.max(np.abs(r.tangential_forces))
    assert worst < BALANCED_SHARE_TOLERANCE * share + straight, (
        f"balanced cant: tangential force {worst:.0f} N vs share {share:.0f} N")
    # and it lowers the offload and derail factors against no cant
    assert np.max(r.offload_factor()) < 0.1 * np.max(runs[R].offload_factor())
    assert np.max(r.derail_factor()) < 0.1 * np.max(runs[R].derail_factor())


def test_dimensionless_contact_forces_use_the_papers_shares(runs):
    """Fig. 17: normal over the wheel's weight share, tangential over the centrifugal share."""
    r = runs[5000.0]
    d = r.dimensionless_contact_forces()
    car = r.scenario.train.vehicles[0]
    share = car.total_mass * r.scenario.speed**2 / r.scenario.track_radius / 4.0
    np.testing.assert_allclose(d[..., 2], r.tangential_forces / share, rtol=1e-12)
    np.testing.assert_allclose(d[..., 0], r.normal_forces[..., 0] / (car.total_mass * 9.81 / 8),
                               rtol=1e-12)
    # the inner (right, +Z^t) wheel is unloaded and the outer loaded, summing to two shares
    # (per axle to 5e-5: the curve-geometry yaw couple also shifts load between axles; over
    # the whole car exactly)
    np.testing.assert_allclose(d[0, :, 0] + d[0, :, 1], 2.0, rtol=5e-5)
    assert np.sum(d[0, :, :2]) == pytest.approx(8.0, rel=1e-6)  # Omega^2 terms: ~1e-7
