"""What the bit-identity checks share: a dataset's digest, and the comparison of recorded digests with
those of files flown now."""
import hashlib

import numpy as np

# Metrics added since the digests were recorded (flying on past a failure: failure.stop = false).
# They are new datasets of every file, not changed ones; tests/sim/test_monitor.cpp and
# test_closed_loop.cpp check them.
ADDED_SINCE = {"recovered", "time_outside"}


def digest(a):
    """SHA-256 (20 hex digits) of a dataset's values: numbers as little-endian bytes, the rest by repr."""
    if isinstance(a, np.ndarray) and a.dtype.kind in "fiu":
        data = np.ascontiguousarray(a.astype(a.dtype.newbyteorder("<"))).tobytes()
    else:
        data = repr(a.tolist() if isinstance(a, np.ndarray) else a).encode()
    return hashlib.sha256(data).hexdigest()[:20]


def compare(want, got, skip=lambda fname, name: False):
    """Prints and returns 0 if every recorded digest (file -> dataset -> digest) is flown again and no
    dataset is new, else lists the differences and returns 1. `skip(file, dataset)`: not compared."""
    bad = []
    for fname, ds in want.items():
        for name, h in ds.items():
            if skip(fname, name):
                continue
            if got.get(fname, {}).get(name) != h:
                bad.append(f"{fname}:/{name}" + (" (missing)" if name not in got.get(fname, {}) else ""))
        for name in got.get(fname, {}):
            if name not in ds:
                bad.append(f"{fname}:/{name} (new dataset, no recorded digest)")
    if bad:
        print(f"{len(bad)} datasets differ from the recorded build:\n  " + "\n  ".join(bad[:60]))
        return 1
    print(f"identical: {sum(len(v) for v in want.values())} datasets in {len(want)} files")
    return 0
