"""Writes the Parquet and Arrow fixtures of tests/cli/columnar.rs as pandas and pyarrow write
them (pyarrow 26, pandas 3): python tests/data/make_columnar_fixtures.py (needs numpy, pandas,
pyarrow; the files are kept in tests/data/columnar, so the tests need none of them)."""
import os

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.feather as feather
import pyarrow.parquet as pq

here = os.path.join(os.path.dirname(os.path.abspath(__file__)), "columnar")
os.makedirs(here, exist_ok=True)
out = lambda name: os.path.join(here, name)

# 90° about z, scalar first in the header (w, x, y, z), with pandas' index and a text column:
# the header decides the order, the extras are ignored.
h = np.sqrt(0.5)
quats = pd.DataFrame(
    {"w": [h, 1.0, 0.0], "x": [0.0, 0.0, 1.0], "y": [0.0, 0.0, 0.0], "z": [h, 0.0, 0.0]},
    index=pd.Index([10, 20, 30], name=None),
)
quats["label"] = ["yaw90", "identity", "roll180"]
quats.to_parquet(out("quats_wxyz.parquet"))  # snappy, pandas' default; index kept
vectors = pd.DataFrame({"x": [1.0, 0.0, 0.0], "y": [0.0, 1.0, 1.0], "z": [0.0, 0.0, 2.0]})
vectors.to_parquet(out("vectors_zstd.parquet"), compression="zstd", index=False)
vectors.to_parquet(out("vectors_gzip.parquet"), compression="gzip", index=False)
# float32 columns, as polars and Spark write f32 data (kept f32).
q32 = pa.table({c: pa.array(quats[c].to_numpy(np.float32)) for c in ["x", "y", "z", "w"]})
q32 = q32.rename_columns(["qx", "qy", "qz", "qw"])
pq.write_table(q32, out("quats_f32.parquet"), compression="snappy", row_group_size=2)
# Feather v2 as pandas writes it (lz4), and an Arrow IPC stream.
quats.reset_index(drop=True).to_feather(out("quats_wxyz.feather"))
with pa.OSFile(out("vectors.arrows"), "wb") as f:
    with pa.ipc.new_stream(f, pa.Table.from_pandas(vectors).schema) as w:
        w.write_table(pa.Table.from_pandas(vectors, preserve_index=False))
# A null in row 1 (0-based) of column y.
pq.write_table(
    pa.table({"x": [1.0, 2.0, 3.0], "y": [0.0, None, 0.0], "z": [0.0, 0.0, 0.0]}),
    out("vectors_null.parquet"),
)
# A dataset: a folder of files read in order of their names (as Spark writes one).
os.makedirs(out("dataset"), exist_ok=True)
for i, part in enumerate([vectors.iloc[:2], vectors.iloc[2:]]):
    part.to_parquet(out(f"dataset/part-{i:05d}.snappy.parquet"), index=False)
open(out("dataset/_SUCCESS"), "w").close()

# The jittered log of tests/cli/timestamps.rs: ±20 % jitter around 10 ms, epoch nanoseconds as
# timestamp[ns], gyro in °/s, accelerometer in g, and a text column.
n = 2000
stamps = [1_700_000_000_000_000_000]
for k in range(1, n):
    jitter = ((k * 7919 + 13) % 1000) / 500.0 - 1.0
    stamps.append(stamps[k - 1] + int(round(10_000_000.0 * (1.0 + 0.2 * jitter))))
stamps = np.array(stamps, dtype=np.int64)
s = (stamps - stamps[0]) * 1e-9
log = pd.DataFrame(
    {
        "t": pd.to_datetime(stamps, unit="ns"),
        "gx": 20.0 * np.sin(0.7 * s),
        "gy": np.full(n, 10.0),
        "gz": 30.0 * np.cos(1.3 * s) - 5.0,
        "ax": 0.05 * np.cos(s),
        "ay": np.full(n, -0.02),
        "az": 1.0 + 0.01 * np.sin(2.0 * s),
        "device": ["phone"] * n,
    }
)
assert log["t"].dtype == "datetime64[ns]"
log.to_parquet(out("jitter_log.parquet"), index=False, row_group_size=700)
# The same log with t as plain int64 nanoseconds (needs --time-unit ns).
log.assign(t=stamps).to_parquet(out("jitter_log_int.parquet"), index=False)
# The same log as an Arrow IPC stream (for standard input).
table = pa.Table.from_pandas(log, preserve_index=False)
with pa.OSFile(out("jitter_log.arrows"), "wb") as f:
    with pa.ipc.new_stream(f, table.schema) as w:
        w.write_table(table, max_chunksize=500)
