"""Writes the .npz fixtures as np.savez and np.savez_compressed do (numpy's _savez: a zip64
archive, one NAME.npy member per array, opened with force_zip64=True), from the NPY fixtures,
with the standard library only: python3 tests/data/make_npz_fixtures.py"""
import os
import zipfile

here = os.path.join(os.path.dirname(os.path.abspath(__file__)), "npy")


def savez(name, arrays, compression):
    with zipfile.ZipFile(os.path.join(here, name), "w", compression, allowZip64=True) as z:
        for key, npy in arrays:
            with open(os.path.join(here, npy), "rb") as f:
                data = f.read()
            with z.open(key + ".npy", "w", force_zip64=True) as member:
                member.write(data)


both = [("vectors", "vectors_f64.npy"), ("quats", "quats_f64.npy")]
savez("arrays.npz", both, zipfile.ZIP_STORED)
savez("arrays_compressed.npz", both, zipfile.ZIP_DEFLATED)
# np.savez(f, v): the only array, named arr_0.
savez("only_compressed.npz", [("arr_0", "vectors_f64.npy")], zipfile.ZIP_DEFLATED)

# An archive whose vectors hold a NaN at row 1 (the error must name the row as for .npy).
import math
import struct

with open(os.path.join(here, "vectors_f64.npy"), "rb") as f:
    bad = bytearray(f.read())
start = 10 + struct.unpack("<H", bad[8:10])[0]
bad[start + 8 * 4 : start + 8 * 5] = struct.pack("<d", math.nan)
with zipfile.ZipFile(os.path.join(here, "nan.npz"), "w", zipfile.ZIP_DEFLATED, allowZip64=True) as z:
    with z.open("vectors.npy", "w", force_zip64=True) as member:
        member.write(bytes(bad))
