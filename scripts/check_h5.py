#!/usr/bin/env python3
"""Check a clonk HDF5 file with h5py (that is, with the C libhdf5).

Usage:
    check_h5.py FILE [--spec SPEC.json] [--quiet]

Always checked (the clonk convention, docs/hdf5-schema.md):
  * for the kind named by the root attribute ``clonk_file``, the required
    members exist and their shapes agree;
  * the root attribute ``clonk_schema`` is an integer >= 1;
  * every dataset has string attributes ``unit`` and ``description``,
    the description not empty;
  * every dataset is readable in full (libhdf5 verifies the fletcher32
    checksums of chunked datasets on the way).

With ``--spec`` a JSON object adds expectations:

    {
      "root_attrs": {"clonk_schema": 1},
      "groups": ["run", "run/sensors"],
      "group_attrs": {"run": {"integrator": "HHT-alpha"}},
      "datasets": {
        "run/time": {
          "dtype": "f64",            # f64 | i64 | u32 | string
          "shape": [1000],
          "unit": "s",
          "description": "sample times",
          "values": [0.0, 0.001],    # compared element-wise (flattened, row-major)
          "rtol": 0.0,               # relative tolerance for "values" (default 0: exact)
          "attrs": {"fs": 1000.0},
          "ramp": [0.0, 0.5]         # every element i equals 0.0 + 0.5 i, exactly
        }
      }
    }

"values" may be shorter than the dataset: then only the first elements are
compared. Exit status 0 when every check passes, 1 when one fails (each
failure is printed), 2 on bad usage or when h5py is missing.
"""

import argparse
import json
import math
import sys

try:
    import h5py
    import numpy as np
except ImportError as exc:  # pragma: no cover - exercised by the Rust test's skip path
    print(f"check_h5.py: h5py not available ({exc})", file=sys.stderr)
    sys.exit(2)

DTYPES = {"f64": "f8", "i64": "i8", "u32": "u4"}


def text(value):
    """Attribute or element as str (fixed-length strings arrive as bytes)."""
    if isinstance(value, (bytes, np.bytes_)):
        return value.decode("utf-8")
    if isinstance(value, np.ndarray) and value.dtype.kind == "S":
        return [v.decode("utf-8") for v in value.tolist()]
    return value


def same(expected, actual, rtol):
    if isinstance(expected, str) or isinstance(actual, str):
        return expected == actual
    if isinstance(expected, (list, tuple)):
        actual = list(np.asarray(actual).ravel()) if not isinstance(actual, list) else actual
        return len(expected) == len(actual) and all(
            same(e, a, rtol) for e, a in zip(expected, actual)
        )
    a = float(actual)
    e = float(expected)
    if math.isnan(e):
        return math.isnan(a)
    return abs(a - e) <= rtol * abs(e) if rtol > 0 else a == e


def check_kind(f):
    """Required members and shape agreement for the kind named by the root
    attribute clonk_file (docs/hdf5-schema.md, "Checking a file")."""
    kind = text(f.attrs.get("clonk_file"))
    if kind is None:
        return []
    out = []

    def shape(path):
        obj = f.get(path)
        if not isinstance(obj, h5py.Dataset):
            out.append(f"/{path}: required for a {kind} file, missing")
            return None
        return list(obj.shape)

    def expect(path, got, want):
        if got is not None and None not in want and got != want:
            out.append(f"/{path}: shape {got}, the schema needs {want}")

    if kind == "run":
        t = shape("run/time")
        n = t[0] if t else None
        sensors = f.get("run/sensors")
        if not isinstance(sensors, h5py.Group):
            out.append("/run/sensors: required for a run file, missing")
        else:
            for name in sensors:
                expect(f"run/sensors/{name}", shape(f"run/sensors/{name}"), [n])
        events = f.get("run/events")
        if isinstance(events, h5py.Group):
            e = shape("run/events/time")
            for name in events:
                expect(f"run/events/{name}", shape(f"run/events/{name}"), [e[0] if e else None])
    elif kind == "modes":
        fr = shape("modes/frequency")
        m = fr[0] if fr else None
        n = f["modes/n"][0] if shape("modes/n") else None
        if shape("modes/m") and m is not None and f["modes/m"][0] != m:
            out.append(f"/modes/m: {f['modes/m'][0]}, but {m} frequencies")
        expect("modes/shapes", shape("modes/shapes"), [None if n is None else int(n), m])
        expect("modes/kind", shape("modes/kind"), [m])
    elif kind == "superelement":
        d = shape("superelement/dof_names")
        r = d[0] if d else None
        expect("superelement/M", shape("superelement/M"), [r, r])
        expect("superelement/K", shape("superelement/K"), [r, r])
        expect("superelement/invariants/mass", shape("superelement/invariants/mass"), [1])
    elif kind == "sweep":
        st = shape("sweep/status")
        c = st[0] if st else None
        pn = shape("sweep/parameters/names")
        kn = shape("sweep/metrics/names")
        expect("sweep/parameters/values", shape("sweep/parameters/values"), [c, pn[0] if pn else None])
        expect("sweep/metrics/values", shape("sweep/metrics/values"), [c, kn[0] if kn else None])
    else:
        out.append(f"/: clonk_file {kind!r} is not run, modes, superelement or sweep")
    return out


def check(path, spec):
    failures = []
    with h5py.File(path, "r") as f:
        schema = f.attrs.get("clonk_schema")
        if schema is None or not np.issubdtype(np.asarray(schema).dtype, np.integer) or int(schema) < 1:
            failures.append(f"/: root attribute clonk_schema missing or not an integer >= 1 ({schema!r})")

        # Names first, objects opened one by one: an object libhdf5 cannot
        # open is reported as a failure of that object, not a crash.
        names = []
        f.visit(names.append)
        datasets = []
        for name in names:
            try:
                obj = f[name]
            except Exception as exc:
                failures.append(f"/{name}: libhdf5 cannot open it: {exc}")
                continue
            if isinstance(obj, h5py.Dataset):
                datasets.append(name)
        for name in datasets:
            ds = f[name]
            for key in ("unit", "description"):
                value = text(ds.attrs.get(key))
                if not isinstance(value, str):
                    failures.append(f"/{name}: attribute {key!r} missing or not a string")
            if text(ds.attrs.get("description")) == "":
                failures.append(f"/{name}: empty description")
            try:
                ds[()]
            except Exception as exc:  # libhdf5 reports checksum errors here
                failures.append(f"/{name}: unreadable: {exc}")

        failures.extend(check_kind(f))

        for key, expected in spec.get("root_attrs", {}).items():
            actual = text(f.attrs.get(key))
            if actual is None or not same(expected, actual, 0.0):
                failures.append(f"/: attribute {key!r} is {actual!r}, expected {expected!r}")

        for group in spec.get("groups", []):
            if not isinstance(f.get(group), h5py.Group):
                failures.append(f"/{group}: group missing")

        for group, attrs in spec.get("group_attrs", {}).items():
            g = f.get(group)
            if not isinstance(g, h5py.Group):
                failures.append(f"/{group}: group missing")
                continue
            for key, expected in attrs.items():
                actual = text(g.attrs.get(key))
                if actual is None or not same(expected, actual, 0.0):
                    failures.append(f"/{group}: attribute {key!r} is {actual!r}, expected {expected!r}")

        for name, want in spec.get("datasets", {}).items():
            ds = f.get(name)
            if not isinstance(ds, h5py.Dataset):
                failures.append(f"/{name}: dataset missing")
                continue
            dtype = want.get("dtype")
            if dtype == "string":
                if ds.dtype.kind not in ("S", "O", "U"):
                    failures.append(f"/{name}: dtype {ds.dtype}, expected string")
            elif dtype is not None and ds.dtype != np.dtype("<" + DTYPES[dtype]):
                failures.append(f"/{name}: dtype {ds.dtype}, expected {dtype}")
            if "shape" in want and list(ds.shape) != list(want["shape"]):
                failures.append(f"/{name}: shape {list(ds.shape)}, expected {want['shape']}")
            for key in ("unit", "description"):
                if key in want and text(ds.attrs.get(key)) != want[key]:
                    failures.append(f"/{name}: {key} {text(ds.attrs.get(key))!r}, expected {want[key]!r}")
            for key, expected in want.get("attrs", {}).items():
                actual = text(ds.attrs.get(key))
                if actual is None or not same(expected, actual, 0.0):
                    failures.append(f"/{name}: attribute {key!r} is {actual!r}, expected {expected!r}")
            if "ramp" in want:
                offset, step = want["ramp"]
                flat = np.asarray(ds[()]).ravel()
                expected = offset + step * np.arange(flat.size, dtype=np.float64)
                bad = np.flatnonzero(flat.astype(np.float64) != expected)
                if bad.size:
                    i = int(bad[0])
                    failures.append(f"/{name}[{i}]: {flat[i]!r}, expected {expected[i]!r} "
                                    f"({bad.size} of {flat.size} elements differ)")
            if "values" in want:
                flat = ds[()].ravel()
                if dtype == "string" or flat.dtype.kind in ("S", "O"):
                    flat = [text(v) for v in flat.tolist()]
                else:
                    flat = flat.tolist()
                expected = want["values"]
                rtol = float(want.get("rtol", 0.0))
                if len(expected) > len(flat):
                    failures.append(f"/{name}: {len(flat)} elements, expected at least {len(expected)}")
                else:
                    for i, (e, a) in enumerate(zip(expected, flat)):
                        if not same(e, a, rtol):
                            failures.append(f"/{name}[{i}]: {a!r}, expected {e!r} (rtol {rtol})")
                            break
    return datasets, failures


def main():
    parser = argparse.ArgumentParser(description="Check a clonk HDF5 file with h5py.")
    parser.add_argument("file")
    parser.add_argument("--spec", help="JSON file of expected groups, datasets, attributes, values")
    parser.add_argument("--quiet", action="store_true")
    args = parser.parse_args()
    spec = {}
    if args.spec:
        with open(args.spec, encoding="utf-8") as fh:
            spec = json.load(fh)
    try:
        datasets, failures = check(args.file, spec)
    except Exception as exc:  # any libhdf5 refusal is a failed check, not a crash
        print(f"{args.file}: h5py cannot read it: {type(exc).__name__}: {exc}")
        return 1
    for line in failures:
        print(f"{args.file}: {line}")
    if not args.quiet:
        status = "FAILED" if failures else "ok"
        print(f"{args.file}: {len(datasets)} datasets checked with h5py {h5py.__version__} "
              f"(HDF5 {h5py.version.hdf5_version}): {status}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
