"""The 1.16 GB Parquet dataset of docs/benchmarks.md ("The command, streamed in bounded memory"):
2·10⁷ random unit quaternions and vectors (float64), as Parquet written by pyarrow a million rows
at a time and as NPY, in /tmp/big. Needs numpy and pyarrow. Then, with a release build:
  /usr/bin/time -f "%e s %M KB" quatflux rotate --backend cpu --quats /tmp/big/quats.parquet \\
      --vectors /tmp/big/vectors.parquet --out /tmp/big/out_pq.npy
and the same with the .npy inputs; `cmp` the two outputs."""
import os
os.makedirs("/tmp/big", exist_ok=True)
import numpy as np, pyarrow as pa, pyarrow.parquet as pq
n = 20_000_000; chunk = 1_000_000
rng = np.random.default_rng(7)
qw = pq.ParquetWriter('/tmp/big/quats.parquet', pa.schema([(c, pa.float64()) for c in ['qx','qy','qz','qw']]))
vw = pq.ParquetWriter('/tmp/big/vectors.parquet', pa.schema([(c, pa.float64()) for c in ['x','y','z']]))
qs = np.lib.format.open_memmap('/tmp/big/quats.npy', mode='w+', dtype='<f8', shape=(n, 4))
vs = np.lib.format.open_memmap('/tmp/big/vectors.npy', mode='w+', dtype='<f8', shape=(n, 3))
for s in range(0, n, chunk):
    q = rng.normal(size=(chunk, 4)); q /= np.linalg.norm(q, axis=1, keepdims=True)
    v = rng.normal(size=(chunk, 3))
    qs[s:s+chunk] = q; vs[s:s+chunk] = v
    qw.write_table(pa.table({c: q[:, i] for i, c in enumerate(['qx','qy','qz','qw'])}))
    vw.write_table(pa.table({c: v[:, i] for i, c in enumerate(['x','y','z'])}))
qw.close(); vw.close(); qs.flush(); vs.flush()
