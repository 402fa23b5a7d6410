#!/usr/bin/python3
"""Rewrites a demsvc engine checkpoint of version 5 or 6 (DEMCKPT5, DEMCKPT6) as version 4
(DEMCKPT4), the format commit 4d79426 reads, for timing both builds on one state. Version 6's
trailing wall gaps (a count and a double per sphere) go first. Possible only when no sink
has removed a body (v4 has no ids): the v5 header's body count, next id and skin go, the
bodies' three int32s are byte for byte the raw v4 struct (bool, padding, two ints) on
little-endian x86-64, and the trailing body ids (identity) and empty sink tallies go."""
import struct, sys

src, dst = sys.argv[1], sys.argv[2]
data = open(src, 'rb').read()
assert data[:8] in (b'DEMCKPT5', b'DEMCKPT6'), 'not a v5 or v6 checkpoint'
ns, nc, nw, np_, nb, next_id = struct.unpack_from('<QQQQQq', data, 8)
if data[:8] == b'DEMCKPT6':
    gaps, = struct.unpack_from('<Q', data, len(data) - 8 - 8 * ns) if len(data) > 8 * ns else (None,)
    assert gaps in (0, ns), 'no wall gaps at the end of a v6 checkpoint'
    data = data[:len(data) - 8 - 8 * gaps]
assert nb == next_id, f'{next_id - nb} bodies were removed: v4 cannot hold that'
removed_count, = struct.unpack_from('<Q', data, len(data) - 8)
assert removed_count == 0, 'sink tallies present'
tail = 8 + 4 * nb + 8
ids_at = len(data) - tail
count, = struct.unpack_from('<Q', data, ids_at)
assert count == nb, f'body id count {count} != {nb}'
ids = struct.unpack_from(f'<{nb}i', data, ids_at + 8)
assert all(ids[b] == b for b in range(nb)), 'ids are not the indices'
out = b'DEMCKPT4' + data[8:40] + data[64:ids_at]
open(dst, 'wb').write(out)
print(f'{src}: {ns} spheres, {nc} clumps, {nb} bodies -> {dst} ({len(out)} bytes)')
