"""The byte-bounded LRU cache that keeps sweep memory flat."""

import numpy as np

from modesim.cache import ByteLRU, nbytes


def test_evicts_least_recently_used_past_the_budget():
    cache: ByteLRU[np.ndarray] = ByteLRU(3 * 800)
    for k in range(3):
        cache.put(k, np.zeros(100))  # 800 bytes each
    assert cache.get(0) is not None  # 0 is now the most recently used
    cache.put(3, np.zeros(100))
    assert 1 not in cache and {0, 2, 3} <= {k for k in range(4) if k in cache}
    assert cache.size <= cache.budget


def test_an_entry_larger_than_the_budget_is_not_kept():
    cache: ByteLRU[np.ndarray] = ByteLRU(100)
    cache.put("big", np.zeros(1000))
    assert "big" not in cache and cache.size == 0 and cache.puts == 1


def test_size_estimates():
    assert nbytes(np.zeros((10, 10), complex)) == 1600
    assert nbytes((np.zeros(10), np.zeros(10))) >= 160
