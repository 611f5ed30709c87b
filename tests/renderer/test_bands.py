"""Bands: per-pixel work split over threads — every item once, errors surfaced, same images."""

import threading

import numpy as np
import pytest

import explorer as ex
from explorer.renderer.bands import BAND_BLOCK, Bands, band_slices, serial
from explorer.renderer.render import Renderer


@pytest.mark.parametrize("n, parts", [(0, 1), (1, 1), (10, 3), (100_003, 2), (7, 7)])
def test_band_slices_cover_the_range_in_order(n, parts):
    slices = band_slices(n, parts)
    assert len(slices) == parts
    assert [s.start for s in slices[1:]] == [s.stop for s in slices[:-1]]
    assert slices[0].start == 0 and slices[-1].stop == n
    lengths = [s.stop - s.start for s in slices]
    assert max(lengths) - min(lengths) <= 1


@pytest.mark.parametrize("workers", [1, 2, 3])
def test_every_item_is_visited_once_in_blocks(workers):
    n = 100_001
    hits = np.zeros(n, dtype=np.int64)
    threads, sizes = set(), []
    lock = threading.Lock()

    def job(b):
        with lock:
            hits[b] += 1
            threads.add(threading.get_ident())
            sizes.append(b.stop - b.start)
    with Bands(workers) as bands:
        bands(n, job, block=4096, min_band=1000)
    assert (hits == 1).all()
    assert max(sizes) <= 4096
    # the caller works on the first band; the pool's threads take the others (an idle one may
    # take two)
    assert len(threads) == 1 if workers == 1 else 2 <= len(threads) <= workers


def test_small_work_stays_on_the_calling_thread():
    seen = []
    with Bands(2) as bands:
        bands(1000, lambda b: seen.append((b, threading.get_ident())))   # < MIN_BAND items
    assert seen == [(slice(0, 1000), threading.get_ident())]


def test_default_blocks_are_larger_with_several_threads():
    sizes = []
    with Bands(2) as bands:
        bands(4 * BAND_BLOCK, lambda b: sizes.append(b.stop - b.start))
    assert max(sizes) == BAND_BLOCK
    sizes.clear()
    serial(4 * BAND_BLOCK, lambda b: sizes.append(b.stop - b.start))
    assert max(sizes) < BAND_BLOCK


def test_an_error_in_any_band_is_raised_after_all_bands_finished():
    done = []

    def job(b):
        if b.start == 0:
            raise RuntimeError("first band failed")
        done.append(b)
    with Bands(2) as bands, pytest.raises(RuntimeError, match="first band failed"):
        bands(40_000, job, block=40_000, min_band=1000)
    assert done and done[0].stop == 40_000        # the other band ran to its end


@pytest.mark.parametrize("workers", [0, -1, 1.5, True, "2"])
def test_bad_worker_counts_are_refused(workers):
    with pytest.raises(ValueError, match="workers must be a whole number >= 1"):
        Bands(workers)


@pytest.mark.parametrize("camera", [ex.Camera(position=(0.4, 1.5, 4.5)),
                                    ex.Camera(position=(0.4, 1.5, 4.5), parallel_projection=True,
                                              parallel_scale=1.2)])
@pytest.mark.parametrize("shading", ["flat", "vertex", "pixel"])
def test_threads_do_not_change_the_image(shading, camera):
    """The same pixels in one band or in two: the same colours (to the last bits of the sum)."""
    scene = ex.Scene(mesh=ex.MeshSpec("sphere", 40), camera=camera,
                     lights=(ex.PointLight((3, 3, 5), attenuation=(1, 0.1, 0.01)),
                             ex.PointLight((-3, 1, 4), intensity=0.5)))
    frames = {}
    for workers in (1, 2):
        renderer = Renderer(workers=workers)
        try:
            frames[workers] = renderer.render_models(scene, ("phong", "blinn-phong"), shading, (256, 256))
        finally:
            renderer.close()
    assert frames[1]["phong"].mask.sum() > 2 * 16384            # really split in two bands
    for model in ("phong", "blinn-phong"):
        one, two = frames[1][model].rgb, frames[2][model].rgb
        np.testing.assert_allclose(two, one, rtol=1e-14, atol=1e-15)
        assert (two[~frames[2][model].mask] == 0).all()
