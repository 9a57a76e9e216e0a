"""The chunk thread pool, including in a forked child process."""

import multiprocessing

import numpy as np

from hybridpm import Design, inverse_kinematics
from hybridpm.kinematics.inverse import _CHUNK
from hybridpm.parallel import for_chunks


def test_every_chunk_is_done_once():
    seen = np.zeros(10_000, dtype=int)

    def work(s):
        seen[s] += 1

    for_chunks(work, seen.size, 999)
    assert np.all(seen == 1)


def _child_ik(queue):
    poses = np.tile(Design(1000, 1500, 2000).reset_pose, (4 * _CHUNK, 1))
    queue.put(float(inverse_kinematics(Design(1000, 1500, 2000), poses)[-1, 3]))


def test_a_forked_child_can_use_the_pool_after_the_parent_did():
    inverse_kinematics(Design(1000, 1500, 2000), np.zeros((4 * _CHUNK, 6)) + [0, 0, 2000, 0, 0, 0])
    ctx = multiprocessing.get_context("fork")
    queue = ctx.Queue()
    child = ctx.Process(target=_child_ik, args=(queue,))
    child.start()
    child.join(timeout=60)
    assert child.exitcode == 0
    assert queue.get(timeout=5) == 2000.0
