# Many queries in one process: resident memory stays within a small bound (nothing
# leaks per query, in the module or the library).
import ctypes
import time

import pytest

from conftest import CMU, SAMPLE_TAKE, SANITIZED, ps


def resident_bytes():
    # Freed memory the allocator still holds goes back to the system first, so that
    # what is left is what is live (reading a clip swings it by the file's size).
    ctypes.CDLL("libc.so.6").malloc_trim(0)
    with open("/proc/self/statm") as statm:
        return int(statm.read().split()[1]) * 4096


@pytest.mark.skipif(SANITIZED, reason="AddressSanitizer's quarantine holds freed memory")
def test_two_hundred_queries_do_not_grow_resident_memory(index):
    clip = CMU / "bvh-daz" / "14" / "14_07.bvh"
    motion = ps.read_motion(str(clip))
    positions = motion["positions"][100:300].astype("float64")
    take = ps.read_take(str(SAMPLE_TAKE))
    kinds = [
        lambda: index.query_positions(positions, motion["joint_names"], motion["parents"], motion["fps"],
                                      end_sites=motion["end_sites"]),
        lambda: index.query_take_arrays(take["times"], take["quaternions"], take["angles"]),
        lambda: index.query_take(str(SAMPLE_TAKE), method="dspm-pca"),
        lambda: index.query_example(str(clip), 100, 300),
    ]
    first = [query() for query in kinds for _ in range(5)][::5]  # warm up allocator pools and caches
    started = time.perf_counter()
    before = resident_bytes()
    for i in range(200):
        assert kinds[i % 4]() == first[i % 4]
    grown = resident_bytes() - before
    print(f"200 queries in {time.perf_counter() - started:.2f} s; resident memory grew {grown / 1e6:.2f} MB")
    assert grown < 2e6
