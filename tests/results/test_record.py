"""`record.Record`: a result read like the Dataset it becomes, and `to_dataset` faithful to it."""

from __future__ import annotations

import numpy as np
import pytest

from ektdae.results.record import Record


def _record() -> Record:
    y = np.linspace(0.0, 2.0, 5)
    data = {
        "nu": ("y", np.linspace(0.1, 0.5, 5)),
        "region": ("y", np.array(["bed", "bed", "collisional", "collisional", "collisional"]).astype(str)),
        "p": ((), 1.25),
        "has_bed": ((), np.int8(1)),
    }
    rec = Record(data, coords={"y": y, "r": ("y", y / 2.0)}, attrs={"R": 2.0, "segments": "[3, 4]"})
    rec["nu"].attrs.update(units="1", long_name="solid volume fraction")
    return rec


def test_a_record_reads_like_a_dataset():
    rec = _record()
    assert list(rec.variables) == ["nu", "region", "p", "has_bed", "y", "r"]  # data first, as xarray orders them
    assert list(rec.data_vars) == ["nu", "region", "p", "has_bed"] and list(rec) == list(rec.data_vars)
    assert float(rec["p"]) == 1.25 and int(rec["has_bed"]) == 1 and rec["p"].dims == ()
    assert rec["y"].dims == ("y",) and rec["r"].dims == ("y",) and rec["nu"].dtype == np.float64
    assert "nu" in rec and "y" in rec and "T" not in rec
    with pytest.raises(KeyError, match="T"):
        rec["T"]


def test_to_dataset_holds_the_same_variables_dtypes_and_attributes_in_order():
    rec = _record()
    ds = rec.to_dataset()
    assert list(ds.variables) == list(rec.variables) and list(ds.coords) == ["y", "r"]
    for name, var in rec.variables.items():
        got = ds[name]
        assert got.dims == var.dims and got.dtype == var.dtype, name
        np.testing.assert_array_equal(got.values, var.values)
        assert list(got.attrs.items()) == list(var.attrs.items()), name
    assert list(ds.attrs.items()) == list(rec.attrs.items())
    ds.attrs["R"] = 3.0  # the Dataset's attrs are its own
    assert rec.attrs["R"] == 2.0
