"""Bounded least-recently-used caches of pure planning results, clearable together.

Everything cached here is a pure function of its key (exact floats, frozen arm geometries,
grid sizes), so a hit returns exactly what a recomputation would: caching changes speed, never
results. The caches live for the process, across episodes; :func:`clear_caches` empties them
all (benchmarks measure cold starts with it).
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable, Hashable
from typing import Generic, TypeVar

V = TypeVar("V")

_MISSING = object()  # no value cached (a miss costs no exception)
_ALL: list[LruCache] = []


class LruCache(Generic[V]):
    """A dict bounded to ``maxsize`` entries, evicting the least recently used.

    Args:
        name: shown by :func:`cache_stats`.
        maxsize: number of entries kept.
    """

    def __init__(self, name: str, maxsize: int) -> None:
        self.name = name
        self.maxsize = maxsize
        self.hits = 0
        self.misses = 0
        self._data: OrderedDict[Hashable, V] = OrderedDict()
        _ALL.append(self)

    def get(self, key: Hashable, compute: Callable[[], V]) -> V:
        """The cached value of ``key``, else ``compute()`` (stored, evicting the oldest)."""
        data = self._data
        value = data.get(key, _MISSING)
        if value is _MISSING:
            self.misses += 1
            value = compute()
            data[key] = value
            if len(data) > self.maxsize:
                data.popitem(last=False)
            return value
        self.hits += 1
        data.move_to_end(key)
        return value

    def clear(self) -> None:
        """Drop every entry and reset the counters."""
        self._data.clear()
        self.hits = self.misses = 0

    def __contains__(self, key: Hashable) -> bool:
        """Is ``key`` cached (neither a hit nor a miss, nor made recent)?"""
        return key in self._data

    def __len__(self) -> int:
        return len(self._data)


def clear_caches() -> None:
    """Empty every planning cache of this process (results are unaffected, only speed)."""
    for cache in _ALL:
        cache.clear()


def cache_stats() -> dict[str, tuple[int, int]]:
    """``{name: (hits, misses)}`` of every planning cache since the last clear."""
    return {c.name: (c.hits, c.misses) for c in _ALL}
