# The N-body snapshot reader on several MPI ranks (pvbatch --symmetric): every rank reads
# its piece through the plugin's reader proxy, and the union of the pieces must be the
# serial mesh: the same tets (as 4-tuples of particle IDs, each held by exactly one rank),
# the same orientation, vertex coordinates, densities and parities bit for bit, every
# particle owned by exactly one rank, and the ghost flags on exactly the points another
# rank owns. Error modes check that bad input fails on every rank with the same message
# and empty outputs (the test's TIMEOUT catches a hang).
#
# With --particle-piece the reader (or source) runs with BuildMesh off, and output 0 is the
# Lagrangian particle piece: no cells, the piece's particles then its ghost plane. Then the
# owned particles of the ranks are the serial particles, each on exactly one rank, with
# positions and velocities bit for bit; each ghost plane is the next slab's first plane,
# bit for bit; on every rank the piece is the first points of its tet piece; the Particles
# output and the errors are those of the tet mode.
#
# usage: TestParallelReader.py hdf5 | multifile | format2 | series | thin | zeldovich |
#        truncated | duplicate | nan  [--particle-piece]
import os
import struct
import subprocess
import sys

import numpy as np

from paraview.simple import LoadPlugin, OpenDataFile
from vtkmodules.util.misc import calldata_type
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.util.vtkConstants import VTK_STRING
from vtkmodules.vtkParallelCore import vtkMultiProcessController

LoadPlugin(os.environ["DARKSHEET_PLUGIN"], ns=globals())
controller = vtkMultiProcessController.GetGlobalController()
rank, ranks = controller.GetLocalProcessId(), controller.GetNumberOfProcesses()
assert ranks == int(os.environ["DARKSHEET_RANKS"]), (ranks, os.environ["DARKSHEET_RANKS"])
mode = sys.argv[1]
particle_piece = "--particle-piece" in sys.argv[2:]
data = os.path.join(os.environ["DARKSHEET_DATA"], "gadget4-n32")
out = os.environ["DARKSHEET_OUTPUT"]
DUPLICATEPOINT = 1  # vtkDataSetAttributes::DUPLICATEPOINT


def make_multifile_set(source, directory, files):
    """A GADGET-4 multi-file snapshot snap.0.hdf5 .. snap.<files-1>.hdf5 with the
    particles of `source` split in file order, made by a separate /usr/bin/python3 so that
    h5py's serial HDF5 never shares a process with ParaView's parallel one."""
    script = r"""
import sys, h5py, numpy as np
source, directory, files = sys.argv[1], sys.argv[2], int(sys.argv[3])
with h5py.File(source, "r") as f:
    total = f["Header"].attrs["NumPart_Total"]
    n = int(total[1])
    cuts = [n * i // files for i in range(files + 1)]
    for i in range(files):
        with h5py.File("%s/snap.%d.hdf5" % (directory, i), "w") as g:
            for group in ("Config", "Parameters", "Header"):
                if group in f:
                    f.copy(group, g)
            this = np.array(total)
            this[1] = cuts[i + 1] - cuts[i]
            g["Header"].attrs["NumPart_ThisFile"] = this
            g["Header"].attrs["NumFilesPerSnapshot"] = np.int32(files)
            for name, values in f["PartType1"].items():
                g.create_dataset("PartType1/" + name, data=values[cuts[i]:cuts[i + 1]])
"""
    subprocess.run(["/usr/bin/python3", "-c", script, source, directory, str(files)], check=True)


def piece_arrays(mesh, particles):
    """What rank 0 needs of a piece (or of the serial mesh), as numpy arrays."""
    arrays = {}
    ids = vtk_to_numpy(mesh.GetPointData().GetArray("ParticleID")).astype(np.uint64)
    conn = vtk_to_numpy(mesh.GetCells().GetConnectivityArray()).reshape(-1, 4)
    points = vtk_to_numpy(mesh.GetPoints().GetData()) if mesh.GetNumberOfPoints() else np.zeros((0, 3), np.float32)
    arrays["tet_ids"] = ids[conn]  # connectivity order: orientation
    arrays["tet_xyz"] = points[conn].reshape(-1, 12)
    arrays["density"] = vtk_to_numpy(mesh.GetCellData().GetArray("Density"))
    arrays["parity"] = vtk_to_numpy(mesh.GetCellData().GetArray("StreamParity"))
    arrays["point_ids"] = ids
    ghosts = mesh.GetPointData().GetArray("vtkGhostType")
    arrays["ghost"] = vtk_to_numpy(ghosts) if ghosts else np.zeros(len(ids), np.uint8)
    arrays["has_ghost_array"] = np.array([ghosts is not None])
    arrays["owned_ids"] = vtk_to_numpy(particles.GetPointData().GetArray("ParticleID")).astype(np.uint64)
    fd = mesh.GetFieldData()
    arrays["block"] = vtk_to_numpy(fd.GetArray("LagrangianBlock"))
    arrays["dims"] = vtk_to_numpy(fd.GetArray("LagrangianDimensions"))
    arrays["count"] = vtk_to_numpy(fd.GetArray("NumberOfLagrangianPoints"))
    arrays["mean_density"] = vtk_to_numpy(fd.GetArray("MeanDensity"))
    return arrays


def by_tet(arrays):
    """The tets sorted by their sorted particle-ID tuple, and that key."""
    key = np.sort(arrays["tet_ids"], axis=1)
    order = np.lexsort(key.T[::-1])
    return key[order], {k: arrays[k][order] for k in ("tet_ids", "tet_xyz", "density", "parity")}


def check_union(serial, pieces, label):
    n = int(serial["count"][0])
    nx, ny, nz = (int(v) for v in serial["dims"])
    offset = int(serial["point_ids"].min())
    plane = ny * nz
    for r, p in enumerate(pieces):
        # The slab of the agreed design: cells i in [floor(r nx / P), floor((r+1) nx / P)).
        i0, i1 = r * nx // ranks, (r + 1) * nx // ranks
        assert list(p["block"]) == [i0, i1, 0, ny, 0, nz], (label, r, list(p["block"]))
        assert int(p["count"][0]) == n and p["mean_density"][0] == serial["mean_density"][0]
        point_planes = (p["point_ids"] - offset) // plane
        owned = (point_planes >= i0) & (point_planes < i1)
        assert bool(p["has_ghost_array"][0]) == (ranks > 1), (label, r)
        expected_flags = np.where(owned, 0, DUPLICATEPOINT).astype(np.uint8)
        assert np.array_equal(p["ghost"], expected_flags), (label, r, "ghost flags")
        if ranks > 1 and i1 > i0:
            ghost_planes = set(point_planes[~owned].tolist())
            assert ghost_planes == {i1 % nx}, (label, r, ghost_planes)
        owned_ids = np.unique(p["point_ids"][owned])
        assert np.array_equal(np.sort(p["owned_ids"]), owned_ids), (label, r, "particles output")
        assert len(p["owned_ids"]) == (i1 - i0) * plane
        ghost_plane = plane if ranks > 1 and i1 > i0 else 0
        first_ghost = len(p["owned_ids"])
        assert not owned[first_ghost:first_ghost + ghost_plane].any(), (label, r, "point order")
        assert owned[:first_ghost].all(), (label, r, "point order")
        print("%s rank %d/%d: planes %d..%d, %d owned particles, %d ghost-plane particles, "
              "%d periodic copies (%d of them ghosts), %d points, %d tets" % (
                  label, r, ranks, i0, i1 - 1, first_ghost, ghost_plane,
                  len(p["point_ids"]) - first_ghost - ghost_plane,
                  int(np.count_nonzero(~owned[first_ghost + ghost_plane:])),
                  len(p["point_ids"]), len(p["density"])))
    every = np.concatenate([p["owned_ids"] for p in pieces])
    assert len(every) == n and np.array_equal(np.sort(every), np.arange(offset, offset + n)), (
        label, "each particle owned by exactly one rank")
    union = {k: np.concatenate([p[k] for p in pieces]) for k in ("tet_ids", "tet_xyz", "density", "parity")}
    assert len(union["density"]) == len(serial["density"]), (label, len(union["density"]), len(serial["density"]))
    key_u, u = by_tet(union)
    key_s, s = by_tet(serial)
    assert len(np.unique(key_s, axis=0)) == len(key_s), "serial tets are distinct ID sets"
    assert np.array_equal(key_u, key_s), (label, "not the same tets, or a tet held twice")
    assert np.array_equal(u["tet_ids"], s["tet_ids"]), (label, "orientation")
    assert np.array_equal(u["tet_xyz"].view(np.uint32), s["tet_xyz"].view(np.uint32)), (label, "coordinates")
    assert np.array_equal(u["density"].view(np.uint32), s["density"].view(np.uint32)), (label, "densities")
    assert np.array_equal(u["parity"], s["parity"]), (label, "parities")
    print("%s: union of %d pieces == serial mesh: %d tets, %d particles, %d inverted tets" % (
        label, ranks, len(key_s), n, int(np.count_nonzero(s["parity"] < 0))))


def particle_piece_arrays(piece, particles):
    """What rank 0 needs of a Lagrangian particle piece (or of the serial one)."""
    arrays = {"cells": np.array([piece.GetNumberOfCells()])}
    n = piece.GetNumberOfPoints()
    arrays["xyz"] = vtk_to_numpy(piece.GetPoints().GetData()) if n else np.zeros((0, 3), np.float32)
    arrays["velocity"] = vtk_to_numpy(piece.GetPointData().GetArray("Velocity")).reshape(-1, 3)
    arrays["point_ids"] = vtk_to_numpy(piece.GetPointData().GetArray("ParticleID")).astype(np.uint64)
    ghosts = piece.GetPointData().GetArray("vtkGhostType")
    arrays["ghost"] = vtk_to_numpy(ghosts) if ghosts else np.zeros(n, np.uint8)
    arrays["has_ghost_array"] = np.array([ghosts is not None])
    arrays["owned_ids"] = vtk_to_numpy(particles.GetPointData().GetArray("ParticleID")).astype(np.uint64)
    fd = piece.GetFieldData()
    arrays["field_names"] = np.array(sorted(fd.GetArrayName(i) for i in range(fd.GetNumberOfArrays())))
    for name in arrays["field_names"]:
        array = fd.GetAbstractArray(name)
        if array.IsA("vtkDataArray"):
            arrays["field." + name] = vtk_to_numpy(array).copy()
        else:
            arrays["field." + name] = np.array([array.GetValue(v) for v in range(array.GetNumberOfValues())])
    return arrays


def check_first_points_of_tet_piece(piece, tets, label):
    """On each rank: the particle piece is the first BlockParticleCount points of the tet
    piece, bit for bit, with the tet piece's field data less PeriodicCopySource."""
    n = len(piece["point_ids"])
    tet_ids = vtk_to_numpy(tets.GetPointData().GetArray("ParticleID")).astype(np.uint64)
    assert len(tet_ids) >= n, (label, rank, len(tet_ids), n)
    assert np.array_equal(piece["point_ids"], tet_ids[:n]), (label, rank, "IDs")
    if n:
        tet_xyz = vtk_to_numpy(tets.GetPoints().GetData())[:n]
        assert np.array_equal(piece["xyz"].view(np.uint32), tet_xyz.view(np.uint32)), (label, rank)
    tet_v = vtk_to_numpy(tets.GetPointData().GetArray("Velocity")).reshape(-1, 3)[:n]
    assert np.array_equal(piece["velocity"].view(np.uint32), tet_v.view(np.uint32)), (label, rank)
    ghosts = tets.GetPointData().GetArray("vtkGhostType")
    assert (ghosts is not None) == bool(piece["has_ghost_array"][0]), (label, rank)
    if ghosts is not None:
        assert np.array_equal(piece["ghost"], vtk_to_numpy(ghosts)[:n]), (label, rank, "ghosts")
    fd = tets.GetFieldData()
    names = sorted(fd.GetArrayName(i) for i in range(fd.GetNumberOfArrays()))
    assert list(piece["field_names"]) == [m for m in names if m != "PeriodicCopySource"], (
        label, rank, list(piece["field_names"]), names)
    for name in names:
        array = fd.GetAbstractArray(name)
        if name not in ("PeriodicCopySource", "PointOrder") and array.IsA("vtkDataArray"):
            # NaN (a header without h) must equal itself: compare the bits.
            assert vtk_to_numpy(array).tobytes() == piece["field." + name].tobytes(), (label, rank, name)
        elif name not in ("PeriodicCopySource", "PointOrder"):
            assert [array.GetValue(v) for v in range(array.GetNumberOfValues())] == list(
                piece["field." + name]), (label, rank, name)


def check_particle_union(serial, pieces, label):
    dims = serial["field.LagrangianDimensions"]
    nx, ny, nz = (int(v) for v in dims)
    n, plane = nx * ny * nz, ny * nz
    offset = int(serial["point_ids"].min()) if n else 0
    order = str(serial["field.PointOrder"][0])
    assert order.startswith("Lagrangian particle piece: no cells;"), (label, order)
    assert "field.PeriodicCopySource" not in serial, label
    # The serial particle piece: the whole grid in Lagrangian order, no ghost array.
    assert int(serial["cells"][0]) == 0 and not serial["has_ghost_array"][0], label
    assert list(serial["field.LagrangianBlock"]) == [0, nx, 0, ny, 0, nz], label
    assert np.array_equal(serial["point_ids"], np.arange(offset, offset + n, dtype=np.uint64)), label
    assert int(serial["field.NumberOfLagrangianPoints"][0]) == n, label
    serial_xyz = serial["xyz"].view(np.uint32)
    serial_v = serial["velocity"].view(np.uint32)
    owned = {"ids": [], "xyz": [], "velocity": []}
    slabs = [(q * nx // ranks, (q + 1) * nx // ranks) for q in range(ranks)]
    for r, p in enumerate(pieces):
        i0, i1 = slabs[r]
        assert list(p["field_names"]) == list(serial["field_names"]), (label, r)
        assert list(p["field.LagrangianBlock"]) == [i0, i1, 0, ny, 0, nz], (label, r)
        assert int(p["cells"][0]) == 0, (label, r, "a particle piece has no cells")
        assert str(p["field.PointOrder"][0]) == order, (label, r)
        for name in serial["field_names"]:
            if name != "LagrangianBlock":
                assert p["field." + name].tobytes() == serial["field." + name].tobytes(), (label, r, name)
        mine = (i1 - i0) * plane
        ghost_plane = plane if ranks > 1 and i1 > i0 else 0
        assert len(p["point_ids"]) == mine + ghost_plane, (label, r, len(p["point_ids"]))
        assert bool(p["has_ghost_array"][0]) == (ranks > 1), (label, r)
        flags = np.r_[np.zeros(mine, np.uint8), np.full(ghost_plane, DUPLICATEPOINT, np.uint8)]
        assert np.array_equal(p["ghost"], flags), (label, r, "ghost flags")
        # Owned planes in block order, then the ghost plane: the next slab's first plane.
        lagrangian = np.r_[np.arange(i0 * plane, i1 * plane),
                           (i1 % nx) * plane + np.arange(ghost_plane)].astype(np.int64)
        assert np.array_equal(p["point_ids"], (lagrangian + offset).astype(np.uint64)), (label, r, "order")
        assert np.array_equal(p["xyz"].view(np.uint32), serial_xyz[lagrangian]), (label, r, "positions")
        assert np.array_equal(p["velocity"].view(np.uint32), serial_v[lagrangian]), (label, r, "velocities")
        if ghost_plane:
            # The next non-empty slab, periodically (empty slabs when ranks > planes).
            following = [slabs[(r + q) % ranks] for q in range(1, ranks + 1)]
            next_begin = [b for b, e in following if e > b][0]
            assert i1 % nx == next_begin, (label, r, i1, next_begin)
        assert np.array_equal(p["owned_ids"], p["point_ids"][:mine]), (label, r, "particles output")
        for key, values in (("ids", p["point_ids"]), ("xyz", p["xyz"]), ("velocity", p["velocity"])):
            owned[key].append(values[:mine])
        print("%s rank %d/%d: planes %d..%d, %d owned particles, ghost plane %s, %d points, 0 cells" % (
            label, r, ranks, i0, i1 - 1, mine, i1 % nx if ghost_plane else "none", len(p["point_ids"])))
    ids = np.concatenate(owned["ids"])
    order_by_id = np.argsort(ids, kind="stable")
    assert np.array_equal(ids[order_by_id], serial["point_ids"]), (label, "each particle owned once")
    xyz = np.concatenate(owned["xyz"])[order_by_id]
    velocity = np.concatenate(owned["velocity"])[order_by_id]
    assert np.array_equal(xyz.view(np.uint32), serial_xyz), (label, "positions")
    assert np.array_equal(velocity.view(np.uint32), serial_v), (label, "velocities")
    print("%s: union of %d particle pieces == serial particles: %d particles, bit-identical" % (
        label, ranks, n))


def rank_file(label, r):
    return os.path.join(out, "%s.rank%d.npz" % (label, r))


def run_valid(files, times, label, dims=None, source=None):
    reader = source if source is not None else OpenDataFile(files)
    if dims:
        reader.LagrangianDimensions = dims
    if particle_piece:
        return run_valid_particle_piece(reader, times, label)
    reader.BuildMesh = 1  # the tets (ParaView's default, Automatic, would give particles here)
    for t in times:
        reader.UpdatePipeline(t) if t is not None else reader.UpdatePipeline()
        algorithm = reader.GetClientSideObject()
        arrays = piece_arrays(algorithm.GetOutputDataObject(0), algorithm.GetOutputDataObject(1))
        np.savez(rank_file("%s.t%s" % (label, t), rank), **arrays)
    compare_with_serial(algorithm, times, label, piece_arrays, check_union)


def run_valid_particle_piece(reader, times, label):
    algorithm = reader.GetClientSideObject()

    def update(t, build_mesh):
        reader.BuildMesh = build_mesh
        reader.UpdatePipeline(t) if t is not None else reader.UpdatePipeline()
        return algorithm.GetOutputDataObject(0), algorithm.GetOutputDataObject(1)

    for t in times:
        piece, particles = update(t, 0)
        arrays = particle_piece_arrays(piece, particles)
        bytes_per_particle = 1024.0 * piece.GetActualMemorySize() / max(1, piece.GetNumberOfPoints())
        print("%s rank %d/%d: particle piece %.1f bytes per particle" % (label, rank, ranks, bytes_per_particle))
        np.savez(rank_file("%s.t%s" % (label, t), rank), **arrays)
        tets, tet_particles = update(t, 1)  # collective, as every update
        check_first_points_of_tet_piece(arrays, tets, "%s a=%s" % (label, t))
        tet_owned = vtk_to_numpy(tet_particles.GetPointData().GetArray("ParticleID"))
        assert np.array_equal(tet_owned, arrays["owned_ids"]), (label, rank, "Particles output")
    reader.BuildMesh = 0
    compare_with_serial(algorithm, times, label, particle_piece_arrays, check_particle_union)


def compare_with_serial(algorithm, times, label, arrays_of, check):
    """On rank 0, the union of the ranks' saved pieces against the serial output: the same
    reader asked for one piece of one (no collective)."""
    controller.Barrier()
    if rank == 0:
        for t in times:
            if t is None:
                algorithm.UpdatePiece(0, 1, 0)
            else:
                algorithm.UpdateTimeStep(t, 0, 1, 0)
            serial = arrays_of(algorithm.GetOutputDataObject(0), algorithm.GetOutputDataObject(1))
            pieces = [dict(np.load(rank_file("%s.t%s" % (label, t), r))) for r in range(ranks)]
            check(serial, pieces, "%s a=%s" % (label, t))
    controller.Barrier()


def run_invalid(file, expected, label):
    errors = []

    @calldata_type(VTK_STRING)
    def on_error(caller, event, message):
        # vtkErrorMacro's text: "ERROR: In <file>, line <n>\n<class> (<address>): <what>"
        errors.append(message.split("): ", 1)[-1].strip())

    reader = OpenDataFile(file)
    reader.BuildMesh = 0 if particle_piece else 1
    reader.GetClientSideObject().AddObserver("ErrorEvent", on_error)
    reader.UpdatePipeline()
    algorithm = reader.GetClientSideObject()
    cells = algorithm.GetOutputDataObject(0).GetNumberOfCells()
    points = algorithm.GetOutputDataObject(0).GetNumberOfPoints()
    particles = algorithm.GetOutputDataObject(1).GetNumberOfPoints()
    message = " | ".join(errors)
    print("%s rank %d/%d: %d cells, %d points, %d particles, error: %s" % (
        label, rank, ranks, cells, points, particles, message))
    assert cells == 0 and points == 0 and particles == 0, (label, rank, "outputs must be empty")
    assert os.path.basename(file) in message, (label, rank, message)
    assert any(e in message for e in expected), (label, rank, message)
    with open(rank_file(label, rank) + ".txt", "w") as f:
        f.write(message)
    controller.Barrier()
    if rank == 0:
        messages = [open(rank_file(label, r) + ".txt").read() for r in range(ranks)]
        assert len(set(messages)) == 1, (label, "not the same error on every rank", messages)
        print("%s: the same error on all %d ranks" % (label, ranks))


if mode == "hdf5":
    run_valid(os.path.join(data, "hdf5", "snapshot_003.hdf5"), [None], "hdf5")
elif mode == "multifile":
    directory = os.path.join(out, "multifile")
    if rank == 0:
        os.makedirs(directory, exist_ok=True)
        make_multifile_set(os.path.join(data, "hdf5", "snapshot_002.hdf5"), directory, 2)
    controller.Barrier()
    run_valid(os.path.join(directory, "snap.0.hdf5"), [None], "multifile")
elif mode == "format2":
    run_valid(os.path.join(data, "format2", "snapshot_001"), [None], "format2")
elif mode == "thin":
    # A 2 x 128 x 128 grid: with 3 ranks, rank 0 owns no plane and gives an empty piece.
    run_valid(os.path.join(data, "hdf5", "snapshot_000.hdf5"), [None], "thin", [2, 128, 128])
elif mode == "zeldovich":
    # The Zel'dovich source answers piece requests the same way (40 planes: uneven slabs).
    web = ZeldovichSource(GridSize=40, BoxSize=100000.0, Redshift=0.5, Seed=7)
    run_valid(None, [None], "zeldovich", source=web)
elif mode == "series":
    files = [os.path.join(data, "hdf5", "snapshot_%03d.hdf5" % i) for i in range(4)]
    scale_factors = OpenDataFile(files).TimestepValues
    run_valid(files, [scale_factors[0], scale_factors[2]], "series")
elif mode in ("truncated", "duplicate", "nan"):
    source = open(os.path.join(data, "format2", "snapshot_000"), "rb").read()
    if mode == "truncated":
        bad, expected = source[: len(source) // 2], ["snapshot_000_truncated"]
        name = "snapshot_000_truncated"
    elif mode == "nan":
        # The last particle's x (the POS payload starts at byte 240 of this format-2 file
        # with GADGET-4's 192-byte header): only the last rank reads it, the others must
        # fail with its message.
        at = 240 + 12 * (32768 - 1)
        bad = source[:at] + struct.pack("<f", float("nan")) + source[at + 4 :]
        name, expected = "snapshot_000_nan", ["has a non-finite position"]
    else:
        # The ID block is last: particle 1 gets particle 0's ID. Only the ranks holding
        # that plane see it; the others must fail too.
        ids = len(source) - 4 - 4 * 32768
        bad = source[: ids + 4] + source[ids : ids + 4] + source[ids + 8 :]
        # The lowest failing rank may be the one missing particle 1's ID instead.
        name, expected = "snapshot_000_duplicate", ["duplicate particle ID", "is missing"]
    path = os.path.join(out, name)
    if rank == 0:
        with open(path, "wb") as f:
            f.write(bad)
    controller.Barrier()
    run_invalid(path, expected, mode)
else:
    raise SystemExit("FAIL: unknown mode " + mode)
print("rank %d: done" % rank)
