"""Association (greedy, Hungarian) and the track life cycle."""

from __future__ import annotations

import numpy as np
import pytest

from catpose.tracking.associate import (
    AssociationConfig,
    TrackBook,
    associate,
    compensated_points,
    distance_costs,
)

INF = np.inf


def test_greedy_and_hungarian_differ_where_they_should():
    costs = np.array([[1.0, 2.0], [2.0, 100.0]])
    g = associate(costs, "greedy")
    h = associate(costs, "hungarian")
    assert g.pairs.tolist() == [[0, 0], [1, 1]]  # smallest first, then what is left
    assert h.pairs.tolist() == [[0, 1], [1, 0]]  # total 4 < 101


@pytest.mark.parametrize("method", ["greedy", "hungarian"])
def test_forbidden_pairs_and_leftovers(method):
    costs = np.array([[INF, 3.0, INF], [INF, 1.0, INF], [INF, INF, INF]])
    m = associate(costs, method)
    assert m.pairs.tolist() == [[1, 1]]
    assert m.unmatched_detections == (0, 2) and m.unmatched_tracks == (0, 2)
    empty = associate(np.zeros((0, 3)), method)
    assert empty.pairs.shape == (0, 2) and empty.unmatched_tracks == (0, 1, 2)


def test_distance_costs_gate_category_and_offsets():
    cfg = AssociationConfig(gate=0.5, gate_growth=1.0)
    det = compensated_points(np.array([[100.0, 100.0], [300.0, 100.0]]), np.array([[-10.0, 0.0], [0.0, 0.0]]))
    assert det[0].tolist() == [90.0, 100.0]
    tracks = np.array([[80.0, 100.0], [300.0, 130.0]])
    c = distance_costs(det, tracks, [40.0, 40.0], [40.0, 40.0], cfg, ["cup", "cup"], ["cup", "shoe"])
    assert c[0, 0] == pytest.approx(10.0)  # within 0.5·40
    assert np.isinf(c[1, 1])  # 30 px is within the gate, but other category
    assert np.isinf(c[0, 1]) and np.isinf(c[1, 0])
    # 30 px > 20 px gate; one missed frame doubles the gate to 40 px
    c2 = distance_costs(det[1:], tracks[1:], [40.0], [40.0], cfg, track_missed=np.array([0.0]))
    c3 = distance_costs(det[1:], tracks[1:], [40.0], [40.0], cfg, track_missed=np.array([1.0]))
    assert np.isinf(c2[0, 0]) and c3[0, 0] == pytest.approx(30.0)


def _step(book, points, scores=None, cats=None, tracks=None):
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    n = len(points)
    scores = np.full(n, 0.9) if scores is None else np.asarray(scores)
    cats = cats or ["cup"] * n
    tracks = tracks if tracks is not None else {}
    return book.step(points, np.full(n, 40.0), scores, cats,
                     {i: tracks.get(i, np.zeros(2)) for i in book.tracks},
                     {i: 40.0 for i in book.tracks})


def test_birth_loss_after_n_missed_and_redetection():
    book = TrackBook(AssociationConfig(max_missed=2))
    r = _step(book, [[10, 10], [200, 10]], scores=[0.9, 0.1])
    assert r.born == ((0, 1),)  # the 0.1 detection starts nothing
    pos = {1: np.array([10.0, 10.0])}
    r = _step(book, [[12, 10]], tracks=pos)
    assert r.matched == ((0, 1),) and not r.born
    # two missed frames: still alive (coasting); the third loses it
    assert _step(book, [], tracks=pos).missed == (1,)
    r = _step(book, [[14, 10]], tracks=pos)
    assert r.redetected == (1,) and r.matched == ((0, 1),)  # re-detected, same id
    assert book.tracks[1].redetections == 1 and book.tracks[1].hits == 3
    for _ in range(2):
        assert _step(book, [], tracks=pos).missed == (1,)
    r = _step(book, [], tracks=pos)
    assert r.lost == (1,) and not book.tracks
    r = _step(book, [[14, 10]])
    assert r.born == ((0, 2),)  # a new id after the loss


def test_two_objects_keep_their_ids():
    book = TrackBook(AssociationConfig(method="hungarian"))
    _step(book, [[50, 50], [150, 50]])
    ids = {}
    for t in range(1, 6):
        pts = [[150 - 2 * t, 50], [50 + 2 * t, 50]]  # reported in swapped order
        exp = {1: np.array([50.0 + 2 * (t - 1), 50.0]), 2: np.array([150.0 - 2 * (t - 1), 50.0])}
        r = _step(book, pts, tracks=exp)
        ids = r.assigned
    assert ids == {0: 2, 1: 1}


def test_bad_input():
    book = TrackBook()
    _step(book, [[1, 1]])
    with pytest.raises(ValueError, match="no expected centre"):
        book.step(np.zeros((0, 2)), np.zeros(0), np.zeros(0), [])
    with pytest.raises(ValueError, match="method"):
        AssociationConfig(method="auction")
    with pytest.raises(ValueError, match=r"\(D, T\) matrix"):
        associate(np.zeros(3))
