"""Track files: a round trip keeps every field; a bad file is an InputError."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from flightsim import ideal_track, load_track, save_track
from scenarios.errors import InputError
from tests.flightsim.conftest import flight


def test_round_trip_keeps_every_field(tmp_path: Path) -> None:
    tr = flight([[500.0, 500.0], [1500.0, 500.0]])
    path = save_track(tr, tmp_path / "t")
    assert path.name == "t.npz"
    back = load_track(path)
    for f in dataclasses.fields(tr):
        a, b = getattr(tr, f.name), getattr(back, f.name)
        if isinstance(a, np.ndarray):
            np.testing.assert_array_equal(a, b, err_msg=f.name)
            assert a.dtype == b.dtype
        else:
            assert a == b or (a != a and b != b), f.name  # NaN == NaN here


def test_ideal_track_round_trips_too(tmp_path: Path) -> None:
    tr = ideal_track(np.array([[0.0, 0.0], [100.0, 0.0]]), 10.0, 50.0)
    back = load_track(save_track(tr, tmp_path / "ideal.npz"))
    assert back.status == "completed" and back.n == tr.n


def test_bad_files_are_input_errors(tmp_path: Path) -> None:
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"not a zip")
    with pytest.raises(InputError):
        load_track(junk)
    other = tmp_path / "other.npz"
    np.savez(other, x=np.zeros(3))
    with pytest.raises(InputError, match="not a tether-track"):
        load_track(other)
    with pytest.raises(InputError):
        load_track(tmp_path / "missing.npz")
