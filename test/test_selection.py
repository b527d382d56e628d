"""Choosing from a Pareto set: the preference grammar, alternatives, representative subsets."""
import numpy as np
import pytest

from moea_planner.core import ConfigError
from moea_planner.core.selection import (_hypervolumes, extremes, parse_preference,
                                         representative, route_alternatives)

#: A hand-built set: (length, safety = -clearance, smoothness in degrees).
SET = np.array([[10.0, -0.10, 30.0],     # 0 shortest, least safe
                [11.0, -0.40, 20.0],     # 1 the knee
                [14.0, -0.90, 25.0],     # 2 safest
                [13.0, -0.30, 5.0],      # 3 smoothest
                [12.0, -0.50, 40.0]])    # 4


@pytest.mark.parametrize("text, expected", [
    ("", 1), ("knee", 1), (" KNEE ", 1), ("shortest", 0), ("safest", 2), ("smoothest", 3),
    ("weights:1,0,0", 0), ("weights:0,1,0", 2), ("weights:0,0,1", 3), ("weights:1,1,0", 1),
    ("min-clearance:0.45", 4), ("min-clearance:0.4", 1), ("min-clearance:2", 2),
    ("max-length:12.5", 4), ("max-length:13", 4), ("max-length:10.5", 0), ("max-length:9", 0),
])
def test_each_preference_picks_its_path(text, expected):
    assert parse_preference(text).select(SET) == expected


@pytest.mark.parametrize("text, reason", [
    ("fastest", "unknown preference"), ("weights:1,2", "three"), ("weights:a,b,c", "three numbers"),
    ("weights:0,0,0", "not all 0"), ("weights:-1,1,1", ">= 0"), ("min-clearance:", "needs a number"),
    ("min-clearance:-1", ">= 0"), ("max-length:0", "> 0"), ("max-length:inf", "finite"),
    ("shortest:3", "unknown preference"),
])
def test_bad_preferences_are_rejected_naming_them(text, reason):
    with pytest.raises(ConfigError, match=reason) as info:
        parse_preference(text, field="--select")
    assert info.value.field == "--select" and repr(text) in str(info.value)


def test_ties_in_an_extreme_are_broken_by_the_other_objectives():
    tied = np.array([[10.0, -0.1, 9.0], [10.0, -0.3, 9.0], [10.0, -0.3, 1.0]])
    assert extremes(tied)[0] == 2


def test_route_alternatives_are_each_routes_best_compromise_best_first():
    routes = np.array([0, 0, 1, 1, 2])
    alternatives = route_alternatives(SET, routes, 5)
    assert sorted(alternatives) == [1, 3, 4] and alternatives[0] == 1
    assert route_alternatives(SET, routes, 2) == alternatives[:2]


def test_representative_keeps_what_comes_first_then_adds_hypervolume():
    rng = np.random.default_rng(1)
    x = np.sort(rng.random(60))
    front = np.column_stack([x, 1 - x, rng.random(60)])
    keep = representative(front, 8, first=[5, 5, 40])
    assert len(keep) == 8 and {5, 40} <= set(keep) and keep == sorted(keep)
    assert representative(front, 100) == list(range(60))


def test_small_hypervolumes_equal_an_exact_grid_count():
    rng = np.random.default_rng(3)
    points = np.round(rng.random((4, 5, 3)) * 8) / 8          # on a 1/8 lattice
    ref = np.ones(3)
    cells = (np.stack(np.meshgrid(*[np.arange(8) / 8 + 1 / 16] * 3, indexing="ij"), -1)
             .reshape(-1, 3))
    for k in range(len(points)):
        covered = (cells[:, None, :] >= points[k][None, :, :]).all(axis=2).any(axis=1)
        assert _hypervolumes(points[k:k + 1], ref)[0] == pytest.approx(covered.sum() / 512)


def test_keep_representative_puts_the_selected_extremes_and_routes_first():
    from moea_planner.core.selection import keep_representative

    rng = np.random.default_rng(2)
    x = np.sort(rng.random(50))
    objectives = np.column_stack([x, 1 - x, rng.random(50)])
    routes = (np.arange(50) % 4 == 0).astype(int) + (np.arange(50) == 7) * 2   # 3 routes
    keep = keep_representative(objectives, routes, 8, selected=20)
    assert len(keep) == 8 and 20 in keep and keep == sorted(keep)
    assert set(extremes(objectives)) <= set(keep)
    assert len({int(routes[k]) for k in keep}) == 3
    assert keep_representative(objectives, routes, 0, 20) == list(range(50))
    assert keep_representative(objectives, routes, 60, 20) == list(range(50))


def _eager_greedy(objectives, count, first):
    """The greedy hypervolume subset with every gain recomputed at each step (the slow
    reference for the lazy search)."""
    from moea_planner.core.selection import _contributions, normalised

    chosen = list(dict.fromkeys(first))
    z, ref = normalised(objectives), np.full(3, 1.1)
    left = [i for i in range(len(z)) if i not in chosen]
    while len(chosen) < count:
        gains = _contributions(z[left], z[chosen], ref)
        chosen.append(left.pop(int(np.argmax(gains))))
    return sorted(chosen)


@pytest.mark.parametrize("count", [3, 12, 40, 70])
def test_the_lazy_greedy_subset_equals_the_eager_one(count, monkeypatch):
    from moea_planner.core import selection

    rng = np.random.default_rng(count)
    x, y = rng.random(90), rng.random(90)
    front = np.column_stack([x, y, 2 - x - y + 0.2 * rng.random(90)])
    lazy = representative(front, count, first=[4, 0])
    # The reference never reduces the intersections to their non-dominated ones (70 rows
    # pass _REDUCE_ABOVE), so it also checks that reduction.
    monkeypatch.setattr(selection, "_REDUCE_ABOVE", 10**6)
    assert lazy == _eager_greedy(front, count, [4, 0])


def test_hypervolumes_ignore_padding_at_the_reference_point():
    rng = np.random.default_rng(4)
    points = rng.random((3, 6, 3))
    padded = np.concatenate([points, np.ones((3, 4, 3))], axis=1)
    assert np.allclose(_hypervolumes(padded, np.ones(3)), _hypervolumes(points, np.ones(3)))
