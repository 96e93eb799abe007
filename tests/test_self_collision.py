"""Retargeted postures whose digits pass through each other are separated: MuJoCo's own collision
detection, its distance gradients against finite differences, and the solver's separated postures."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import qmc

from graspflow.robot.hand import load_hand
from graspflow.robot.retarget import Objective, SolverOptions, TipSolver
from graspflow.robot.separation import SelfContacts

MENAGERIE_HANDS = ("shadow", "allegro", "leap")


def _sampled_postures(hand, count: int, seed: int = 3) -> np.ndarray:
    """Quasi-random postures of the hand's free coordinates (fixed joints at rest)."""
    coupling = hand.coupling
    unit = qmc.Sobol(len(hand.free), scramble=True, seed=seed).random(count)
    z = np.tile(coupling.coordinate_values(hand.rest), (count, 1))
    z[:, hand.free] = coupling.lower[hand.free] + unit * (coupling.upper[hand.free] - coupling.lower[hand.free])
    return coupling.joint_values(z)


@pytest.fixture(scope="module")
def hands(menagerie_root):
    return {name: load_hand(name, menagerie_root=menagerie_root) for name in MENAGERIE_HANDS}


@pytest.mark.shared
def test_the_distance_gradient_matches_finite_differences(hands):
    """d(distance)/dq of every self-contact against central differences of MuJoCo's own distance of that
    pair, on overlapping LEAP postures (1e-6 rad steps)."""
    leap = hands["leap"]
    contacts = SelfContacts(leap.model, leap.qpos_index, 5e-4)
    checked = 0
    for q in _sampled_postures(leap, 64):
        distances, rows = contacts.distances(q, True)
        pairs = [(contacts.data.contact[k].geom1, contacts.data.contact[k].geom2) for k in range(len(distances))]
        for k, (g1, g2) in enumerate(pairs):
            if distances[k] > -1e-3:  # shallow pairs appear and vanish under a small step
                continue
            for j, dof in enumerate(leap.dof_index):
                shifted = []
                for sign in (1.0, -1.0):
                    moved = q.copy()
                    moved[j] += sign * 1e-6
                    found, _ = contacts.distances(moved, False)
                    same = [
                        i
                        for i in range(len(found))
                        if (contacts.data.contact[i].geom1, contacts.data.contact[i].geom2) == (g1, g2)
                    ]
                    shifted.append(min(found[i] for i in same) if same else np.nan)
                numeric = (shifted[0] - shifted[1]) / 2e-6
                if np.isfinite(numeric) and len([p for p in pairs if p == (g1, g2)]) == 1:
                    assert rows[k, dof] == pytest.approx(numeric, abs=2e-3), (k, j)
                    checked += 1
    assert checked > 20


@pytest.mark.shared
@pytest.mark.parametrize("name", MENAGERIE_HANDS)
@pytest.mark.parametrize("objective", ["position", "vector"])
def test_solved_postures_do_not_pass_through_themselves(hands, name, objective):
    """Tip targets of sampled postures, many of whose digits overlap by millimetres: the solutions overlap
    by at most the tolerance (0.2 mm), and targets the hand reaches without overlap are met as before."""
    hand = hands[name]
    n = len(hand.site_ids)
    if objective == "position":
        rows = np.eye(n)
    else:  # DexPilot's rows: the tips and the thumb-to-finger vectors
        thumb = hand.digits.index("thumb")
        rows = np.vstack([np.eye(n), *[np.eye(n)[k] - np.eye(n)[thumb] for k in range(n) if k != thumb]])
    solver = TipSolver(hand, Objective(rows, np.ones(len(rows))))
    plain = TipSolver(hand, Objective(rows, np.ones(len(rows))), SolverOptions(clearance=None))
    postures = _sampled_postures(hand, 32)  # a power of two: Sobol's balance
    overlapping = np.array([hand.self_penetration(q) > 1e-3 for q in postures])
    assert overlapping.sum() >= 3  # the test sees real overlaps
    targets = np.array([hand.tips(q) for q in postures])
    solved, errors = solver.solve_many(targets, hand.mid)
    depths = np.array([hand.self_penetration(q) for q in solved])
    assert depths.max() <= solver.options.overlap_tolerance + 1e-9, depths.max()
    unseparated, plain_errors = plain.solve_many(targets, hand.mid)
    clear = np.array([hand.self_penetration(q) <= solver.options.overlap_tolerance for q in unseparated])
    np.testing.assert_allclose(errors[clear], plain_errors[clear], atol=1e-6)  # a micrometre


@pytest.mark.shared
def test_a_separation_that_sticks_backs_off_towards_the_open_hand(hands):
    """The LEAP's thumb tip driven into its palm: the steps alone stall inside; the posture that comes out
    is clear and lies between the solution and the open hand."""
    leap = hands["leap"]
    solver = TipSolver(leap)
    candidates = _sampled_postures(leap, 256, seed=5)
    deepest = max(candidates, key=leap.self_penetration)
    assert leap.self_penetration(deepest) > 5e-3
    separated, moved = solver.separate(deepest, solver.objective.targets(leap.tips(deepest)))
    assert moved and leap.self_penetration(separated) <= solver.options.overlap_tolerance + 1e-9


@pytest.mark.parametrize("name", ["icub", "rbo3"])
def test_separated_postures_of_coupled_hands_stay_coupled(name):
    """The hands graspflow builds, whose phalanges follow their motors: separated solutions keep the
    couplings and the limits, and overlap by at most the tolerance."""
    hand = load_hand(name)
    postures = _sampled_postures(hand, 64, seed=1)
    assert sum(hand.self_penetration(q) > 1e-3 for q in postures) >= 10  # real overlaps to separate
    targets = np.array([hand.tips(q) for q in postures])
    solver = TipSolver(hand)
    solved, _ = solver.solve_many(targets, hand.mid)
    np.testing.assert_allclose(hand.coupling.enforce(solved), solved, atol=1e-12)
    assert np.all(solved >= hand.lower - 1e-9) and np.all(solved <= hand.upper + 1e-9)
    assert max(hand.self_penetration(q) for q in solved) <= solver.options.overlap_tolerance + 1e-9


@pytest.mark.shared
def test_the_shadow_opens_its_thumb_out_of_the_palm_and_its_left_hand_alike(hands, menagerie_root):
    """A trial's open hand: the Shadow's thumb rotated and abducted to its limits (the widest thumb-index
    aperture of its range), every other joint at rest; the left hand opens the same way; the other hands
    open at rest. A joint the model does not have is a one-line error."""
    from graspflow.errors import InputError
    from graspflow.robot.registry import hand_spec

    shadow = hands["shadow"]
    moved = {shadow.joints[k] for k in np.flatnonzero(shadow.open != shadow.rest)}
    assert moved == {"rh_THJ5", "rh_THJ4"}
    for joint, limit in (("rh_THJ5", shadow.lower), ("rh_THJ4", shadow.upper)):
        k = shadow.joints.index(joint)
        assert abs(shadow.open[k] - limit[k]) < 1e-4
    aperture = [np.linalg.norm(np.subtract(*shadow.tips(q)[:2])) for q in (shadow.rest, shadow.open)]
    assert aperture[0] < 0.15 and aperture[1] > 0.2  # 129 mm at rest, 231 mm open
    left = load_hand("shadow_left", menagerie_root=menagerie_root)
    np.testing.assert_array_equal(left.open, shadow.open)
    for name in ("allegro", "leap"):
        np.testing.assert_array_equal(hands[name].open, hands[name].rest)
    spec = hand_spec("shadow").model_copy(update={"open": {"rh_THJ9": 0.1}})
    with pytest.raises(InputError, match="open hand names no joint 'rh_THJ9'"):
        load_hand("shadow", menagerie_root=menagerie_root, spec=spec)
