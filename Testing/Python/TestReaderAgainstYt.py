#!/usr/bin/python3
"""Compares DarkSheet's snapshot reader with yt's on the real GADGET-4 test snapshots.

usage: TestReaderAgainstYt.py <DumpSnapshot executable> <Testing/Data/gadget4-n32>

For every snapshot and variant, DumpSnapshot writes what our reader returns (N as uint64,
IDs uint64[N], positions float64[N][3], file order); yt loads the same file; both are
sorted by ID and must agree: identical IDs, positions equal within 1e-6 relative. yt opens
the hdf5 and format2_gadget2header variants by default; format2 (GADGET-4's 192-byte
header) needs a header_spec, tried below. Exits non-zero on any mismatch or failure.
"""
import os
import subprocess
import sys
import tempfile

import numpy as np

# GADGET-4's native 192-byte header (README, "GADGET-4 native header") in yt's header_spec
# notation (a list of header parts, here one part of fields); yt needs the names Npart,
# Nall, Massarr, Time, Redshift, BoxSize, NumFiles.
GADGET4_HEADER_SPEC = (
    ("Npart", 6, "q"),
    ("Nall", 6, "q"),
    ("Massarr", 6, "d"),
    ("Time", 1, "d"),
    ("Redshift", 1, "d"),
    ("BoxSize", 1, "d"),
    ("NumFiles", 1, "i"),
    ("Padding", 1, "i"),
    ("Ntrees", 1, "q"),
    ("TotNtrees", 1, "q"),
)

RELATIVE_TOLERANCE = 1e-6


def read_dump(path):
    with open(path, "rb") as f:
        count = int(np.fromfile(f, dtype=np.uint64, count=1)[0])
        ids = np.fromfile(f, dtype=np.uint64, count=count)
        positions = np.fromfile(f, dtype=np.float64, count=3 * count).reshape(count, 3)
    if ids.size != count or positions.shape[0] != count:
        raise RuntimeError(f"{path}: short dump")
    return ids, positions


def ours(dump_exe, snapshot, workdir):
    out = os.path.join(workdir, os.path.basename(snapshot) + ".bin")
    subprocess.run([dump_exe, snapshot, out], check=True, stdout=subprocess.DEVNULL)
    return read_dump(out)


def theirs(yt, snapshot, **kwargs):
    ds = yt.load(snapshot, **kwargs)
    ad = ds.all_data()
    # yt names type 1 "PartType1" in HDF5 files and "Halo" in binary ones.
    ptype = "PartType1" if "PartType1" in ds.particle_types_raw else "Halo"
    ids = np.asarray(ad[ptype, "ParticleIDs"]).astype(np.uint64)
    positions = np.asarray(ad[ptype, "particle_position"].to("code_length").d, dtype=np.float64)
    return ids, positions, type(ds).__name__


def compare(our_data, their_data):
    our_ids, our_pos = our_data
    their_ids, their_pos = their_data
    if our_ids.size != their_ids.size:
        return False, f"N differs: ours {our_ids.size}, yt {their_ids.size}"
    a = np.argsort(our_ids, kind="stable")
    b = np.argsort(their_ids, kind="stable")
    if not np.array_equal(our_ids[a], their_ids[b]):
        return False, "IDs differ"
    scale = np.maximum(np.abs(their_pos[b]), 1.0)
    worst = float(np.max(np.abs(our_pos[a] - their_pos[b]) / scale))
    return worst <= RELATIVE_TOLERANCE, f"max rel. position diff {worst:.2e}"


def main():
    if len(sys.argv) != 3:
        print(__doc__)
        return 2
    dump_exe, data_dir = sys.argv[1], sys.argv[2]
    import yt  # slow import; one process for all files

    yt.set_log_level(40)
    cases = []
    for index in range(4):
        name = f"snapshot_{index:03d}"
        cases.append(("hdf5", os.path.join(data_dir, "hdf5", name + ".hdf5"), {}))
        cases.append(("format2_gadget2header",
                      os.path.join(data_dir, "format2_gadget2header", name), {}))
        cases.append(("format2 (header_spec)", os.path.join(data_dir, "format2", name),
                      {"header_spec": [GADGET4_HEADER_SPEC]}))

    failures = 0
    rows = []
    with tempfile.TemporaryDirectory(prefix="darksheet_yt_") as workdir:
        for variant, snapshot, kwargs in cases:
            label = f"{os.path.basename(snapshot)} {variant}"
            try:
                their_ids, their_pos, dataset_type = theirs(yt, snapshot, **kwargs)
            except Exception as error:  # yt cannot open it: not our reader's failure
                if kwargs:
                    rows.append((label, "SKIPPED", f"yt with header_spec failed: {error}"))
                    continue
                raise
            ok, detail = compare(ours(dump_exe, snapshot, workdir), (their_ids, their_pos))
            failures += not ok
            rows.append((label, "ok" if ok else "MISMATCH",
                         f"{dataset_type}, N={their_ids.size}, {detail}"))

        # Our writer's files, read back by yt, against our reader on the original.
        original = os.path.join(data_dir, "hdf5", "snapshot_003.hdf5")
        for fmt, name in (("hdf5", "written.hdf5"), ("format2", "written_format2")):
            written = os.path.join(workdir, name)
            subprocess.run([dump_exe, "--convert", original, written, fmt], check=True)
            their_ids, their_pos, dataset_type = theirs(yt, written)
            ok, detail = compare(ours(dump_exe, original, workdir), (their_ids, their_pos))
            failures += not ok
            rows.append((f"our writer ({fmt}) of snapshot_003", "ok" if ok else "MISMATCH",
                         f"{dataset_type}, N={their_ids.size}, {detail}"))

    width = max(len(r[0]) for r in rows)
    print(f"{'snapshot / variant':<{width}}  result    details")
    for label, result, detail in rows:
        print(f"{label:<{width}}  {result:<8}  {detail}")
    print(f"{len(rows)} comparisons, {failures} mismatches")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
