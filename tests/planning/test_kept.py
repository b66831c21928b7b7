"""planning.kept.keep: a bounded store, the oldest answers dropped first."""

from __future__ import annotations

from hypothesis import given
from hypothesis import strategies as st

from planning.kept import keep


@given(keys=st.lists(st.integers(0, 12), max_size=60), most=st.integers(1, 6))
def test_the_store_keeps_the_newest_keys_in_order(keys: list[int], most: int) -> None:
    """Against a plain reference: the newest ``most`` distinct keys put (a key put again keeps
    its first place, as a dict does), each with its last value."""
    store: dict[int, int] = {}
    ref: list[tuple[int, int]] = []
    for i, k in enumerate(keys):
        assert keep(store, k, i, most) == i
        if k in dict(ref):
            ref = [(a, i if a == k else v) for a, v in ref]
        else:
            if len(ref) >= most:
                ref = ref[1:]
            ref.append((k, i))
        assert list(store.items()) == ref
        assert len(store) <= most
