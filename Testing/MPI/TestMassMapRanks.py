"""Mass maps summed across ranks (issue 11, section 3), under mpiexec -np N pvbatch --symmetric.

The 32^3 GADGET-4 snapshot (z = 0) is projected down -z at 256^2 by the GPU mass map
(Phase Space Column Density) and by the exact CPU reference in Column Density mode, from
pieces that each rank owns:
  reader         the reader's output as it comes (distributed once the reader answers piece
                 requests; until then rank 0 holds the whole mesh and the others nothing),
  redistributed  RedistributeDataSet with unique assignment of boundary cells (every tet on
                 exactly one rank),
  partial        the same onto N - 1 partitions, so that one rank's piece is empty (N > 1),
  gathered       the whole mesh on rank 0 (RedistributeDataSet onto one partition), the
                 others empty.
On rank 0 it checks, for every input and both filters:
  - the mass in view equals the snapshot's mass (32768 particles x particle mass: the view
    covers the whole mesh) to 1e-6, and the single-rank run's mass to 1e-6;
  - the image equals the single-rank image to float rounding (printed: the largest
    relative difference over pixels above 1e-6 of the peak, and the largest difference
    relative to the peak over all pixels);
  - the image lives on rank 0 only: ParaView's data information counts its pixels once.
With 'Assign to all regions' (boundary tets on several ranks, unflagged in 5.11) rank 0 must
warn that the mass is overcounted.
Downstream use (updated again, shown, contoured, fetched) must run the filter equally often on
every rank, and Fetch(filter, 0) must return the whole image.
BuildMesh off (the Lagrangian particle piece: no cells; each rank cuts its own slab into
Lagrangian boxes, nothing is exchanged), for the snapshot and a 32^3 Zel'dovich source, GPU
and reference: no rank's piece has a cell and the slabs own every particle once, spread
over the ranks; the mass in view is N m and the one-process tet map's to 1e-6, the image
that map's to float rounding (printed as above); Emission-Absorption over particle pieces
spread over the ranks is refused like spread tets, and a particle piece that only rank 1
cannot read (no ParticleMass) fails on every rank with one message. On one process the
exact reference's Emission-Absorption image of the particle piece (rendered as boxes) must
be the tet mesh's bit for bit.
The single-rank images come from this script's 1-rank run (`--write-serial DIR`, run first
as a ctest fixture), which also checks the inputs against each other at one rank.
Failures must give the same error on every rank, an empty output and no hang:
Emission-Absorption on a mesh spread over the ranks, and a piece that only rank 1 cannot
render (its Density array removed), for both filters.
"""
import builtins
import os
import re
import sys
import zlib

import numpy as np

from paraview import servermanager
from paraview.simple import *  # noqa: F401,F403  (the pvbatch idiom)
from vtkmodules.util.misc import calldata_type
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.util.vtkConstants import VTK_STRING
from vtkmodules.vtkCommonCore import vtkDoubleArray, vtkIntArray
from vtkmodules.vtkParallelCore import vtkCommunicator

RESOLUTION = 256
# Float rounding: each rank rounds its partial image to float once, the sum in double is
# rounded once more; partial pixels are non-negative, so a pixel is within (N + 1) float
# roundings (2^-24 each) of the serial one. Plus the tet-mass rounding of the GPU's two
# geometry paths (Lagrangian particles vs explicit tets, a float Density): one more.
FLOAT_ROUNDINGS = 6

pm = servermanager.vtkProcessModule.GetProcessModule()
rank = pm.GetPartitionId()
ranks = pm.GetNumberOfLocalPartitions()
assert ranks == int(os.environ.get("DARKSHEET_RANKS", ranks)), "rank count"


def say(*words):
    print("[rank %d/%d]" % (rank, ranks), *words, flush=True)


def fail(message):
    """Reports and ends the whole job at once: sys.exit would wait in MPI_Finalize for the
    other ranks, which wait in their next collective for this one (a hang until the ctest
    timeout). A rank leaving without MPI_Finalize makes mpiexec end every rank."""
    print("FAIL [rank %d/%d] %s" % (rank, ranks, message), flush=True)
    sys.stderr.flush()
    os._exit(1)


args = sys.argv[1:]
serial_dir = args[args.index("--serial") + 1] if "--serial" in args else None
write_dir = args[args.index("--write-serial") + 1] if "--write-serial" in args else None

LoadPlugin(os.environ["DARKSHEET_PLUGIN"], ns=globals())
snapshot = os.path.join(os.environ["DARKSHEET_DATA"], "gadget4-n32", "hdf5", "snapshot_003.hdf5")


def local(proxy):
    """This rank's own output of `proxy` (pvbatch --symmetric: every rank has its piece)."""
    return proxy.GetClientSideObject().GetOutputDataObject(0)


def all_reduce(values, op, array_type=vtkDoubleArray):
    """The element-wise reduction of every rank's `values`, on every rank."""
    if ranks == 1:
        return list(values)
    send, receive = array_type(), array_type()
    for v in values:
        send.InsertNextValue(v)
    receive.SetNumberOfValues(len(values))
    pm.GetGlobalController().AllReduce(send, receive, op)
    return [receive.GetValue(i) for i in range(len(values))]


reader = OpenDataFile(snapshot)
reader.BuildMesh = 1  # the tet path (ParaView's default, Automatic, gives particle pieces)
reader.UpdatePipeline()
# In pvbatch --symmetric only rank 0's data information covers every rank, so what the
# properties need (the same on every rank) is reduced here from the ranks' own pieces.
mesh = local(reader)
particle_mass = all_reduce(
    [mesh.GetFieldData().GetArray("ParticleMass").GetValue(0)
     if mesh.GetFieldData().GetArray("ParticleMass") else 0.0], vtkCommunicator.MAX_OP)[0]
snapshot_mass = 32768 * particle_mass


def mesh_bounds(proxy):
    """Bounds of the whole tet mesh that `proxy`'s pieces make up, on every rank."""
    proxy.UpdatePipeline()
    piece = local(proxy)
    mine = piece.GetBounds() if piece.GetNumberOfCells() else [1e300, -1e300] * 3
    reduced = all_reduce([-b if i % 2 == 0 else b for i, b in enumerate(mine)],
                         vtkCommunicator.MAX_OP)
    return [-b if i % 2 == 0 else b for i, b in enumerate(reduced)]


bounds = mesh_bounds(reader)


def inputs():
    yield "reader", reader
    yield "redistributed", RedistributeDataSet(Input=reader, BoundaryMode="Assign to one region")
    if ranks > 1:
        yield "partial", RedistributeDataSet(Input=reader, BoundaryMode="Assign to one region",
                                             NumberOfPartitions=ranks - 1)
        # One partition: the whole mesh on rank 0, the other ranks empty. (ReductionFilter
        # leaves the other ranks their own pieces now that the reader is distributed.)
        yield "gathered", RedistributeDataSet(Input=reader, BoundaryMode="Assign to one region",
                                              NumberOfPartitions=1)


def owned_cells(mesh):
    """Cells of `mesh` that this rank owns (not flagged DUPLICATECELL: another rank's ghost)."""
    ghosts = mesh.GetCellData().GetArray("vtkGhostType")
    if ghosts is None:
        return mesh.GetNumberOfCells()
    return int(np.count_nonzero((vtk_to_numpy(ghosts) & 1) == 0))


def tet_counts(proxy):
    """Every rank's count of its own tets, as a list on every rank."""
    proxy.UpdatePipeline()
    counts = [0] * ranks
    counts[rank] = owned_cells(local(proxy))
    return [int(c) for c in all_reduce(counts, vtkCommunicator.SUM_OP, vtkIntArray)]


def gpu_map(source):
    return PhaseSpaceColumnDensity(Input=source, ViewDirection=[0, 0, -1], ViewUp=[0, 1, 0],
                                   Resolution=[RESOLUTION, RESOLUTION])


def reference_map(source, bounds=bounds):
    # The same parallel view as the GPU map's: centred on the mesh (`bounds`: the whole tet
    # mesh's), the projected bounds fitted with the filter's hair of margin.
    centre = [0.5 * (bounds[2 * a] + bounds[2 * a + 1]) for a in range(3)]
    # (builtins.max: a ProgrammableFilter puts numpy_interface's max into the namespace.)
    half = 0.5 * 1.0001 * builtins.max(bounds[1] - bounds[0], bounds[3] - bounds[2])
    return PhaseSpaceReferenceRender(
        Input=source, Mode=1, ImageSize=[RESOLUTION, RESOLUTION],
        CameraParallelProjection=1, CameraParallelScale=half, CameraFocalPoint=centre,
        CameraPosition=[centre[0], centre[1], bounds[5] + (bounds[5] - bounds[4]) + 1.0],
        CameraViewUp=[0, 1, 0])


def image_of(proxy):
    """(column density on rank 0 or None elsewhere, mass in view, pixel area); checks where
    the image lives."""
    proxy.UpdatePipeline()
    image = local(proxy)
    fd = image.GetFieldData()
    area = fd.GetArray("PixelArea").GetValue(0)
    column = image.GetPointData().GetArray("ColumnDensity")
    info = proxy.GetDataInformation()  # gathered: rank 0's covers all ranks' pieces
    if rank == 0 and info.GetNumberOfPoints() != RESOLUTION * RESOLUTION:
        fail("data information counts %d pixels, not %d: the image is not on one rank"
             % (info.GetNumberOfPoints(), RESOLUTION * RESOLUTION))
    if rank != 0:
        if image.GetNumberOfPoints() != 0:
            fail("rank %d holds %d pixels; the image lives on rank 0 only"
                 % (rank, image.GetNumberOfPoints()))
        return None, None, area
    values = vtk_to_numpy(column).astype(np.float64).reshape(RESOLUTION, RESOLUTION)
    mass = values.sum() * area
    if fd.GetArray("MassInView") is not None:
        reported = fd.GetArray("MassInView").GetValue(0)
        if abs(reported / mass - 1.0) > 1e-12:
            fail("MassInView %.9e is not the image's sum %.9e" % (reported, mass))
    return values, mass, area


def compare(label, values, serial):
    peak = serial.max()
    significant = serial > 1e-6 * peak
    relative = np.abs(values - serial)[significant] / serial[significant]
    absolute = np.abs(values - serial).max() / peak
    worst = relative.max() if relative.size else 0.0
    say("%s: max relative pixel difference to 1 rank %.3e (pixels > 1e-6 peak), max |diff| / peak"
        " %.3e" % (label, worst, absolute))
    limit = FLOAT_ROUNDINGS * 2.0 ** -24
    if not (worst <= limit and absolute <= limit):
        fail("%s: the image differs from the 1-rank image by more than float rounding (%.1e)"
             % (label, limit))


def without_preamble(message):
    """A VTK error or warning without its preamble (file, line, object address)."""
    return re.sub(r"^.*?\(0x[0-9a-fA-F]+\): ", "", message, flags=re.S).strip()


def errors_of(proxy, event="ErrorEvent"):
    """Updates `proxy` and returns the messages (errors, or `event`) its algorithm raised on
    this rank."""
    messages = []

    @calldata_type(VTK_STRING)
    def on_message(caller, event, message):
        messages.append(message)

    algorithm = proxy.GetClientSideObject()
    tag = algorithm.AddObserver(event, on_message)
    proxy.UpdatePipeline()
    algorithm.RemoveObserver(tag)
    return messages


def check_duplication_warning():
    """RedistributeDataSet's 'Assign to all regions' puts boundary tets on several ranks
    without ghost flags (ParaView 5.11): the maps would count them twice, so rank 0 must warn."""
    if ranks == 1:
        return
    duplicated = RedistributeDataSet(Input=reader, BoundaryMode="Assign to all regions")
    counts = tet_counts(duplicated)
    say("Assign to all regions: tets per rank %s, total %d" % (counts, builtins.sum(counts)))
    for kind, make in (("gpu", gpu_map), ("reference", reference_map)):
        proxy = make(duplicated)
        warnings = errors_of(proxy, "WarningEvent")
        if rank == 0:
            say("%s on duplicated tets: %s"
                % (kind, without_preamble(warnings[-1]) if warnings else "(no warning)"))
            if builtins.sum(counts) > 6 * 32768 and not builtins.any("counted once per rank" in w for w in warnings):
                fail("%s: no warning for tets held by several ranks" % kind)
        Delete(proxy)
    Delete(duplicated)


def expect_agreed_error(label, proxy, must_contain):
    """`proxy` must fail on every rank with the same message (no rank hangs or succeeds)."""
    messages = errors_of(proxy)
    points = local(proxy).GetNumberOfPoints()
    text = without_preamble(messages[-1]) if messages else ""
    say("%s: error on this rank: %s" % (label, text or "(none)"))
    digest = zlib.crc32(text.encode()) & 0x7FFFFFFF
    low, high = all_reduce([digest, -digest], vtkCommunicator.MIN_OP, vtkIntArray)
    if not messages or points != 0 or must_contain not in text:
        fail("%s: expected an error containing %r and an empty output" % (label, must_contain))
    if low != -high:
        fail("%s: the ranks report different errors" % label)


# A Density array that only rank 1's piece lacks: rank 1 fails, the others do not.
BREAK_RANK_1 = """
from vtkmodules.vtkParallelCore import vtkMultiProcessController
output = self.GetOutput()
output.ShallowCopy(self.GetInput())
if vtkMultiProcessController.GetGlobalController().GetLocalProcessId() == 1:
    output.GetCellData().RemoveArray("Density")
"""


def check_error_agreement():
    """Failures must not hang and must be reported alike by every rank: Emission-Absorption
    over a mesh spread over the ranks, and a piece that only rank 1 cannot render."""
    if ranks == 1:
        return
    spread = RedistributeDataSet(Input=reader, BoundaryMode="Assign to one region")
    absorbing = PhaseSpaceReferenceRender(Input=spread, Mode=0, ImageSize=[16, 16])
    expect_agreed_error("Emission-Absorption across ranks", absorbing, "Emission-Absorption")
    broken = ProgrammableFilter(Input=spread, OutputDataSetType="vtkUnstructuredGrid",
                                Script=BREAK_RANK_1)
    for kind, make in (("gpu", gpu_map), ("reference", reference_map)):
        proxy = make(broken)
        expect_agreed_error("%s with rank 1's piece broken" % kind, proxy, "on rank 1 of")
        Delete(proxy)
    for proxy in (absorbing, broken, spread):
        Delete(proxy)


def check_downstream_use():
    """ParaView uses the map beyond one UpdatePipeline: updated again, shown in a render view
    (as a slice), fed to a Contour, fetched. Every rank must execute the collective filter
    exactly as often as the others (an extra execution on one rank would hang), and
    Fetch(filter, 0) must return the whole image."""
    spread = RedistributeDataSet(Input=reader, BoundaryMode="Assign to one region")
    mass_map = PhaseSpaceColumnDensity(Input=spread, Resolution=[64, 48])
    executions = [0]
    mass_map.GetClientSideObject().AddObserver(
        "StartEvent", lambda caller, event: executions.__setitem__(0, executions[0] + 1))
    mass_map.UpdatePipeline()
    mass_map.UpdatePipeline()
    # Not where a rank has no X display (MassMapRanks3.NoDisplayOnRank2): ParaView 5.11 then
    # renders on rank 0 alone and hangs in IceT (Documentation/distributed.md).
    displays = all_reduce([1 if os.environ.get("DISPLAY") else 0], vtkCommunicator.MIN_OP,
                          vtkIntArray)[0]
    view = CreateRenderView() if displays else None
    if view is not None:
        view.ViewSize = [64, 64]
        shown = Show(mass_map, view)
        shown.SetRepresentationType("Slice")
        ColorBy(shown, ("POINTS", "ColumnDensity"))
        Render(view)
    else:
        say("downstream use: a rank has no X display, so no render view")
    contour = Contour(Input=mass_map, ContourBy=["POINTS", "ColumnDensity"],
                      Isosurfaces=[1.0])
    contour.UpdatePipeline()
    fetched = servermanager.Fetch(mass_map, 0)
    low, high = all_reduce([executions[0], -executions[0]], vtkCommunicator.MIN_OP, vtkIntArray)
    say("downstream use: the mass map executed %d times on this rank" % executions[0])
    if low != -high:
        fail("downstream use: the ranks executed the mass map %d to %d times" % (low, -high))
    if rank == 0:
        pixels = fetched.GetNumberOfPoints() if fetched else 0
        say("downstream use: Fetch(filter, 0) gave %s with %d pixels"
            % (fetched.GetClassName() if fetched else None, pixels))
        if not fetched or not fetched.IsA("vtkImageData") or pixels != 64 * 48:
            fail("downstream use: Fetch(filter, 0) did not return the whole image")
    for proxy in (contour, mass_map, spread):
        Delete(proxy)
    if view is not None:
        Delete(view)


# ---- BuildMesh off: the Lagrangian particle piece (no cells) ----
ZELDOVICH = dict(GridSize=32, Seed=7, Redshift=1.0)  # 32^3 particles, like the snapshot
PARTICLES = 32768


def particle_source(scene, build_mesh):
    """The scene's source: the snapshot reader or the Zel'dovich source, with or without
    the tets."""
    if scene == "snapshot":
        source = OpenDataFile(snapshot)
    else:
        source = ZeldovichSource(**ZELDOVICH)
    source.BuildMesh = build_mesh
    source.UpdatePipeline()
    return source


def owned_particles(piece):
    """Particles of `piece` that this rank owns (not on the ghost plane: DUPLICATEPOINT)."""
    ghosts = piece.GetPointData().GetArray("vtkGhostType")
    if ghosts is None:
        return piece.GetNumberOfPoints()
    return int(np.count_nonzero((vtk_to_numpy(ghosts) & 1) == 0))


def check_particle_layout(scene, source):
    """The particle piece must have no cell on any rank, its slabs must hold every particle
    once and, on several ranks, be spread over them (else the box path of one rank would
    be tested, not the sum)."""
    piece = local(source)
    mine = [0] * (2 * ranks)
    mine[2 * rank] = owned_particles(piece)
    mine[2 * rank + 1] = piece.GetNumberOfCells()
    counts = [int(c) for c in all_reduce(mine, vtkCommunicator.SUM_OP, vtkIntArray)]
    owned, cells = counts[0::2], counts[1::2]
    say("%s particle piece: owned particles per rank %s, cells %s" % (scene, owned, cells))
    if builtins.any(cells):
        fail("%s: BuildMesh off gave cells: not a particle piece" % scene)
    if builtins.sum(owned) != PARTICLES:
        fail("%s: the slabs own %d particles, not %d" % (scene, builtins.sum(owned), PARTICLES))
    if ranks > 1 and builtins.min(owned) == 0:
        fail("%s: a rank owns no particle; the slabs are not spread over the ranks" % scene)


def particle_mass_of(source):
    fd = local(source).GetFieldData()
    mass = fd.GetArray("ParticleMass").GetValue(0) if fd.GetArray("ParticleMass") else 0.0
    return all_reduce([mass], vtkCommunicator.MAX_OP)[0]


def check_particle_piece_maps(serial, written):
    """BuildMesh off, on every rank count: each rank cuts its own slab into Lagrangian boxes
    and the maps are summed. For the snapshot and the Zel'dovich source, GPU and reference,
    the mass in view must be the particles' (N m) and the tet path's one-process map's to
    1e-6, the image that map's to float rounding (compare prints the largest differences).
    The one-process tet maps: the snapshot's is this script's 'reader' map of one rank; the
    Zel'dovich one is made here by the 1-rank run."""
    for scene in ("snapshot", "zeldovich"):
        tets = particle_source(scene, 1)
        scene_bounds = mesh_bounds(tets)
        keys = {kind: kind if scene == "snapshot" else "zeldovich_" + kind
                for kind in ("gpu", "reference")}
        if write_dir is not None and scene == "zeldovich":
            for kind, make in (("gpu", gpu_map), ("reference", reference_map)):
                proxy = make(tets) if kind == "gpu" else make(tets, scene_bounds)
                values, mass, _ = image_of(proxy)
                if rank == 0:
                    written[keys[kind]], written[keys[kind] + "_mass"] = values, mass
                Delete(proxy)
        Delete(tets)
        particles = particle_source(scene, 0)
        check_particle_layout(scene, particles)
        expected_mass = PARTICLES * particle_mass_of(particles)
        for kind, make in (("gpu", gpu_map), ("reference", reference_map)):
            proxy = make(particles) if kind == "gpu" else make(particles, scene_bounds)
            values, mass, _ = image_of(proxy)
            if rank == 0:
                label = "%s particle piece %s" % (scene, kind)
                baselines = serial if serial is not None else written
                baseline = baselines[keys[kind]]
                tet_mass = float(baselines[keys[kind] + "_mass"])
                say("%s: mass in view %.9e, N m %.9e, ratio - 1 = %.3e; / 1-rank tet map's - 1"
                    " = %.3e" % (label, mass, expected_mass, mass / expected_mass - 1.0,
                                 mass / tet_mass - 1.0))
                if abs(mass / expected_mass - 1.0) > 1e-6 or abs(mass / tet_mass - 1.0) > 1e-6:
                    fail("%s: mass in view differs from N m or from the one-process tet map's"
                         " by more than 1e-6" % label)
                compare(label + " vs the 1-rank tet map", values, baseline)
            Delete(proxy)
        if scene == "snapshot":
            check_particle_piece_errors(particles, scene_bounds)
        Delete(particles)
    say("particle pieces: mass maps on %d ranks == the tet path's one-process maps" % ranks)


# Rank 1's particle piece without ParticleMass: only rank 1 cannot cut its slab into boxes.
BREAK_PIECE_OF_RANK_1 = """
from vtkmodules.vtkParallelCore import vtkMultiProcessController
output = self.GetOutput()
output.ShallowCopy(self.GetInput())
if vtkMultiProcessController.GetGlobalController().GetLocalProcessId() == 1:
    output.GetFieldData().RemoveArray("ParticleMass")
"""


def check_particle_piece_errors(particles, scene_bounds):
    """On several ranks: Emission-Absorption of particle pieces spread over the ranks is
    refused as for spread tets, and a particle piece that only rank 1 cannot read fails on
    every rank with one message (the ranks still reach every collective)."""
    if ranks == 1:
        return
    absorbing = PhaseSpaceReferenceRender(Input=particles, Mode=0, ImageSize=[16, 16])
    expect_agreed_error("Emission-Absorption of particle pieces across ranks", absorbing,
                        "Emission-Absorption")
    Delete(absorbing)
    broken = ProgrammableFilter(Input=particles, OutputDataSetType="vtkUnstructuredGrid",
                                Script=BREAK_PIECE_OF_RANK_1)
    for kind, make in (("gpu", gpu_map), ("reference", reference_map)):
        proxy = make(broken) if kind == "gpu" else make(broken, scene_bounds)
        expect_agreed_error("%s with rank 1's particle piece broken" % kind, proxy,
                            "on rank 1 of %d: Phase Space" % ranks)
        Delete(proxy)
    Delete(broken)


def emission_absorption(source, scene_bounds, spacing, mean_density):
    """The exact reference's emission-absorption RGBA (float, as rendered) of `source` in an
    oblique perspective view, DarkSheet's default maps on log10(rho)."""
    centre = [0.5 * (scene_bounds[2 * a] + scene_bounds[2 * a + 1]) for a in range(3)]
    extent = scene_bounds[1] - scene_bounds[0]
    lut = GetColorTransferFunction("Density")
    pwf = GetOpacityTransferFunction("Density")
    low, high = np.log10(mean_density) - 0.5, np.log10(mean_density) + 3.5
    lut.RescaleTransferFunction(low, high)
    pwf.Points = [low, 0.0, 0.5, 0.0, high, 0.6, 0.5, 0.0]
    render = PhaseSpaceReferenceRender(
        Input=source, Mode=0, ImageSize=[96, 80],
        CameraPosition=[centre[0] + 1.3 * extent, centre[1] + 0.8 * extent,
                        centre[2] + 1.7 * extent],
        CameraFocalPoint=centre, CameraViewUp=[0, 1, 0], CameraViewAngle=30.0,
        ColorTransferFunction=lut, ScalarOpacityFunction=pwf,
        ScalarOpacityUnitDistance=spacing)
    render.UpdatePipeline()
    rgba = vtk_to_numpy(local(render).GetPointData().GetArray("RGBA")).copy()
    Delete(render)
    return rgba


def check_particle_piece_emission_absorption():
    """One process: the exact reference's emission-absorption image of the particle piece
    (the whole grid, rendered as Lagrangian boxes) must be the tet mesh's, bit for bit."""
    if ranks != 1:
        return
    for scene in ("snapshot", "zeldovich"):
        tets = particle_source(scene, 1)
        scene_bounds = mesh_bounds(tets)
        fd = local(tets).GetFieldData()
        box = fd.GetArray("BoxSize").GetValue(0)
        mean = PARTICLES * fd.GetArray("ParticleMass").GetValue(0) / box ** 3
        expected = emission_absorption(tets, scene_bounds, box / 32, mean)
        Delete(tets)
        particles = particle_source(scene, 0)
        got = emission_absorption(particles, scene_bounds, box / 32, mean)
        Delete(particles)
        differing = int(np.count_nonzero((got != expected).any(axis=1)))
        covered = int(np.count_nonzero(expected[:, 3] > 1e-3))
        say("%s: Emission-Absorption of the particle piece vs the tet mesh: %d of %d pixels"
            " differ (%d with opacity > 1e-3), largest difference %.3e"
            % (scene, differing, got.shape[0], covered, float(np.abs(got - expected).max())))
        if covered < got.shape[0] // 4:
            fail("%s: the Emission-Absorption view shows almost nothing: the check is void"
                 % scene)
        if differing:
            fail("%s: the particle piece's Emission-Absorption image is not the tet mesh's"
                 % scene)


serial = None
if serial_dir:
    serial = np.load(os.path.join(serial_dir, "serial.npz"))
written = {}
for name, source in inputs():
    counts = tet_counts(source)
    say("%s: tets per rank %s, total %d" % (name, counts, sum(counts)))
    if sum(counts) != 6 * 32768:
        fail("%s: the pieces hold %d tets, not 6 x 32^3" % (name, sum(counts)))
    if name == "partial" and ranks > 1 and builtins.min(counts) != 0:
        fail("partial: no rank has an empty piece (%s)" % counts)
    for kind, make in (("gpu", gpu_map), ("reference", reference_map)):
        proxy = make(source)
        values, mass, area = image_of(proxy)
        if rank == 0:
            label = "%s %s" % (name, kind)
            say("%s: mass in view %.9e, snapshot mass %.9e, ratio - 1 = %.3e"
                % (label, mass, snapshot_mass, mass / snapshot_mass - 1.0))
            if abs(mass / snapshot_mass - 1.0) > 1e-6:
                fail("%s: mass in view differs from the snapshot's mass by more than 1e-6" % label)
            key = kind
            if write_dir is not None and name == "reader":
                written[key] = values
                written[key + "_mass"] = mass
            baseline = written.get(key) if write_dir is not None else None
            if serial is not None:
                baseline = serial[key]
                serial_mass = float(serial[key + "_mass"])
                say("%s: mass in view / 1-rank mass - 1 = %.3e" % (label, mass / serial_mass - 1.0))
                if abs(mass / serial_mass - 1.0) > 1e-6:
                    fail("%s: mass in view differs from the 1-rank run's by more than 1e-6" % label)
            if baseline is not None:
                compare(label, values, baseline)
        Delete(proxy)

check_particle_piece_maps(serial, written)
check_particle_piece_emission_absorption()

if write_dir is not None and rank == 0:
    os.makedirs(write_dir, exist_ok=True)
    np.savez(os.path.join(write_dir, "serial.npz"), **written)
    say("wrote the 1-rank images to", write_dir)

check_downstream_use()
check_duplication_warning()
check_error_agreement()
say("mass maps across %d ranks: done" % ranks)
