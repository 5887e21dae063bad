"""Writes a Zel'dovich snapshot (GADGET-4 HDF5, one file) for benchmarks that read data the
way users do (Utilities/benchmark-distributed.sh with SNAPSHOT=...): the parallel reader
reads about 1/P of the file on each rank, where the Zel'dovich source computes the whole
grid's FFT on every rank.

Usage: pvpython Utilities/write_zeldovich_snapshot.py PLUGIN GRID OUT.hdf5 [SEED] [REDSHIFT]
(defaults: seed 42, z = 0, the benchmark's Zel'dovich defaults).
"""
import sys

from paraview.simple import LoadPlugin, SaveData

plugin, grid, out = sys.argv[1], int(sys.argv[2]), sys.argv[3]
seed = int(sys.argv[4]) if len(sys.argv) > 4 else 42
redshift = float(sys.argv[5]) if len(sys.argv) > 5 else 0.0
LoadPlugin(plugin, ns=globals())
source = ZeldovichSource(GridSize=grid, Seed=seed, Redshift=redshift)  # noqa: F821
source.BuildMesh = 0  # the particles are what is written; no tets needed
SaveData(out, proxy=source, Format=2)
print(f"wrote {out}: Zel'dovich {grid}^3, seed {seed}, z = {redshift}")
