"""The resumable sweep store: only chunks listed in the manifest count, another sweep is refused,
damage is named, and a store that would not fit on the disk is refused before it starts."""
from __future__ import annotations

import shutil

import numpy as np
import pytest
from sweep_helpers import ROW, task

from thrustvec_opt.errors import ResourceLimitError, SweepStoreError
from thrustvec_opt.studies.grid import Grid
from thrustvec_opt.studies.sweep_store import SweepStore, check_disk


def test_store_trusts_only_chunks_listed_in_the_manifest(tmp_path):
    g = Grid.from_dict({"x": np.arange(6.0)})
    st = SweepStore.open(tmp_path / "s", key="k", size=6, dtype=ROW, description="x: 6 values")
    st.append(task(1.0, np.arange(3), g.points(np.arange(3))))
    # what a kill between a chunk's rename and the manifest's update leaves, and a half-written
    # temporary of a killed writer: neither is read
    np.save(tmp_path / "s" / "chunk-000001.npy", task(1.0, np.arange(3, 6), g.points(np.arange(3, 6))))
    (tmp_path / "s" / ".chunk-000002.npy.999999-x.tmp").write_bytes(b"\x93NUMPY garbage")
    st = SweepStore.open(tmp_path / "s", key="k", size=6, dtype=ROW, description="x: 6 values")
    assert st.done().tolist() == [True, True, True, False, False, False]
    st.append(task(1.0, np.arange(3, 6), g.points(np.arange(3, 6))))  # replaces the unlisted file
    assert st.done().all()
    # another sweep in the same folder is refused, naming both grids
    with pytest.raises(SweepStoreError, match=r"holds another grid \(x: 6 values; this one is y: 2"):
        SweepStore.open(tmp_path / "s", key="other", size=2, dtype=ROW, description="y: 2 values")
    with pytest.raises(SweepStoreError, match="nothing to resume"):
        SweepStore.open(tmp_path / "none", key="k", size=6, dtype=ROW, description="d", resume=True)
    # a listed chunk that was damaged afterwards is named, never silently used
    (tmp_path / "s" / "chunk-000000.npy").write_bytes(b"broken")
    with pytest.raises(SweepStoreError, match="chunk-000000.npy listed in the manifest cannot be read"):
        SweepStore.open(tmp_path / "s", key="k", size=6, dtype=ROW, description="d").done()


def test_rows_come_back_in_grid_order_whatever_order_they_were_stored_in(tmp_path):
    g = Grid.from_dict({"x": np.arange(10.0)})
    st = SweepStore.open(tmp_path / "s", key="k", size=10, dtype=ROW, description="d")
    order = np.random.default_rng(5).permutation(10)
    for part in np.array_split(order, 4):
        st.append(task(3.0, part, g.points(part)))
    st.append(task(3.0, np.array([4]), g.points(np.array([4]))))  # a point stored twice: the same row
    table = st.table()
    assert table.dtype.names == ("x", "y", "error")
    assert table["x"].tolist() == list(range(10)) and table["y"].tolist() == [3.0 * x * x for x in range(10)]
    assert np.concatenate(list(st.windows(rows=3)))["y"].tobytes() == table["y"].tobytes()
    chunk_of, row_of = st.locations()
    assert chunk_of[4] == 4 and row_of[4] == 0  # the last copy wins


def test_a_store_that_would_not_fit_on_the_disk_is_refused(tmp_path):
    free = shutil.disk_usage(tmp_path).free
    check_disk(tmp_path / "not" / "yet" / "there", free / 2)  # the nearest existing folder's disk
    with pytest.raises(ResourceLimitError, match=r"would need ~.* GB on disk but only .* GB are free"):
        check_disk(tmp_path, free)  # 10 % slack
