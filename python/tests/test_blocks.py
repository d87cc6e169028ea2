"""Streaming: the blocks of a run cover it exactly once, in order, as read-only views of the frames the array call
makes; a stream stopped early or failing ends cleanly."""
import numpy as np
import pytest

import morphcl


def collect(stream):
    firsts, blocks = [], []
    for first, block in stream:
        assert not block.flags.writeable
        firsts.append(first)
        blocks.append(block.copy())  # the view is valid until the next step
    return firsts, blocks


def check_cover(firsts, blocks, n_frames):
    covered = []
    for first, block in zip(firsts, blocks):
        covered.extend(range(first, first + block.shape[0]))
    assert covered == list(range(n_frames)), "every frame once, in order"


def test_linear_blocks_cover_the_run_of_many_blocks(rng):
    # 100 003 vertices of float32 are 1.2 MB a frame: 40 frames are three 16 MiB device blocks.
    a, b = rng.normal(size=(100_003, 3)), rng.normal(size=(100_003, 3))
    firsts, blocks = collect(morphcl.linear_blocks([a, b], 40))
    assert len(blocks) >= 3
    check_cover(firsts, blocks, 40)
    np.testing.assert_array_equal(np.concatenate(blocks), morphcl.linear([a, b], 40))


@pytest.mark.parametrize("method", ["affine", "arap", "differential", "intrinsic"])
def test_every_method_streams_what_it_returns(spheres, method):
    a, b, faces = spheres
    if method == "affine":
        args, make = (a, b, 17), (morphcl.affine, morphcl.affine_blocks)
    elif method == "arap":
        args, make = (a, b, faces, 17), (morphcl.arap, morphcl.arap_blocks)
    elif method == "differential":
        args, make = (a, b, faces, 17), (morphcl.differential, morphcl.differential_blocks)
    else:
        p, q = morphcl.bent_arm(0.0), morphcl.bent_arm(1.0)
        args, make = (p, q, 17), (morphcl.intrinsic, morphcl.intrinsic_blocks)
    kwargs = {"onset": np.linspace(0, 0.6, len(a))} if method == "differential" else {}
    firsts, blocks = collect(make[1](*args, **kwargs))
    check_cover(firsts, blocks, 17)
    whole = make[0](*args, **kwargs)
    assert all(block.dtype == whole.dtype for block in blocks)
    np.testing.assert_array_equal(np.concatenate(blocks), whole)


def test_a_selection_streams_its_frames_in_its_order(spheres):
    a, b, _ = spheres
    firsts, blocks = collect(morphcl.affine_blocks(a, b, 17, frames=[9, 2, 5]))
    check_cover(firsts, blocks, 3)
    np.testing.assert_array_equal(np.concatenate(blocks), morphcl.affine(a, b, 17)[[9, 2, 5]])


def test_a_stream_stopped_early_or_closed_ends_its_run(rng):
    a, b = rng.normal(size=(100_003, 3)), rng.normal(size=(100_003, 3))
    stream = morphcl.linear_blocks([a, b], 60)
    first, block = next(stream)
    assert first == 0 and block.shape[0] < 60
    stream.close()  # the run stops at its block; nothing hangs
    with pytest.raises(StopIteration):
        next(stream)
    with morphcl.linear_blocks([a, b], 60) as s:
        for first, block in s:
            break
    del stream, s  # and a stream dropped mid-run frees its thread


def test_a_failing_run_raises_at_the_step_that_meets_it(spheres):
    a, b, faces = spheres
    # A solve that cannot converge in one iteration: the error comes from the stream, with the solver's message.
    stream = morphcl.differential_blocks(a, b, faces, 5, onset=np.linspace(0, 0.6, len(a)), max_iterations=1,
                                         tolerance=1e-7)
    with pytest.raises(morphcl.SolverError) as e:
        list(stream)
    assert e.value.exit_code == 70 and "converge" in str(e.value)
