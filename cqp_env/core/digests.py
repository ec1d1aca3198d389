"""SHA-256 digests of arrays and their comparison with a digest file written before: how the digest benchmarks show
that a speed-up leaves what it computes identical bit for bit."""
from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np

from .storage import write_text_atomic


def array_digest(array) -> str:
    """Hex SHA-256 of an array's dtype, shape and bytes."""
    array = np.ascontiguousarray(array)
    digest = hashlib.sha256(f"{array.dtype.str}{array.shape}".encode())
    digest.update(array.tobytes())
    return digest.hexdigest()[:20]


def report_digests(digests: dict, out=None, compare=None) -> bool:
    """Write {item: {field: digest}} to the JSON file `out`, and print how it compares with the JSON file `compare`
    (the fields that differ, the items missing here); False when a field of that file is not matched."""
    if out:
        write_text_atomic(out, json.dumps(digests, indent=1, sort_keys=True))
    if not compare:
        return True
    reference = json.loads(Path(compare).read_text())
    differ = [f"{item} {name}" for item, fields in reference.items() for name, value in fields.items()
              if digests.get(item, {}).get(name) != value]
    missing = sorted(set(reference) - set(digests))
    fields = sum(len(values) for values in reference.values())
    print(f"{len(digests)} frames ({fields} fields) compared with {compare}: "
          + ("identical bit for bit" if not differ else f"{len(differ)} fields differ: {differ[:20]}")
          + (f"; frames not computed here: {missing}" if missing else ""))
    return not differ and not missing
