"""The Williams design: every ordered pair of conditions follows equally often.

``williams_square(n)`` gives ``n`` rows for ``n`` even, in which every ordered pair (a, b),
a != b, is adjacent exactly once; for ``n`` odd no such square exists, so the code appends the
``n`` mirrored rows and every ordered pair is adjacent exactly twice over the ``2 n`` rows. A
cyclic Latin square (each row the previous one shifted) is balanced in position but not in
sequence: it only ever has ``a`` followed by ``a + 1``.
"""

from __future__ import annotations

from collections import Counter
from itertools import pairwise, permutations

import pytest

from fittsbench.config.scenario import parse_scenario
from fittsbench.runner.executor import expand_trials, williams_square

from ..conftest import small_scenario_dict


def adjacent_pairs(rows: list[list[int]]) -> Counter:
    return Counter(pair for row in rows for pair in pairwise(row))


@pytest.mark.parametrize("n", [2, 4, 6, 8, 12])
def test_even_n_every_ordered_pair_exactly_once(n: int) -> None:
    rows = williams_square(n)
    assert len(rows) == n
    assert adjacent_pairs(rows) == Counter(permutations(range(n), 2))


@pytest.mark.parametrize("n", [3, 5, 7, 9])
def test_odd_n_square_and_mirror_every_ordered_pair_exactly_twice(n: int) -> None:
    rows = williams_square(n)
    assert len(rows) == 2 * n
    assert rows[n:] == [list(reversed(row)) for row in rows[:n]]
    assert adjacent_pairs(rows) == Counter({pair: 2 for pair in permutations(range(n), 2)})


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5, 6, 7, 8])
def test_each_block_of_n_rows_is_a_latin_square(n: int) -> None:
    rows = williams_square(n)
    for block in range(len(rows) // n):
        square = rows[block * n : (block + 1) * n]
        for row in square:
            assert sorted(row) == list(range(n))
        for column in range(n):
            assert sorted(row[column] for row in square) == list(range(n))


def test_trials_of_one_square_of_participants_follow_every_pair_once() -> None:
    """Two rings x two autonomy levels = 4 conditions; 4 participants run one whole square,
    so over them every condition follows every other exactly once."""
    sc = parse_scenario(
        small_scenario_dict(
            human={"participants": 4},
            task={
                "rings": [{"radius_m": 0.06, "width_m": 0.02}, {"radius_m": 0.12, "width_m": 0.01}]
            },
        )
    )
    specs = expand_trials(sc)
    sequences: dict[int, list[tuple[int, int]]] = {}
    for spec in sorted(specs, key=lambda s: (s.participant, s.order)):
        sequences.setdefault(spec.participant, []).append((spec.ring_index, spec.gamma_index))
    assert len(sequences) == 4
    conditions = {c for seq in sequences.values() for c in seq}
    assert len(conditions) == 4
    follows = Counter(pair for seq in sequences.values() for pair in pairwise(seq))
    assert follows == Counter(permutations(sorted(conditions), 2))
