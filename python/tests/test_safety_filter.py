"""ftnav.safety_filter (python/src/safety_filter_binding.cpp) against numpy references."""

import numpy as np
import pytest

import ftnav


def dense(n, dim, seed, speed=2.0):
    """n agents on a jittered lattice of spacing 2.3 m (every pair >= d_c = 2), random velocities."""
    rng = np.random.default_rng(seed)
    side = int(np.ceil(n ** (1.0 / dim)))
    idx = np.stack(np.unravel_index(np.arange(n), (side,) * dim), axis=1)
    x = 2.3 * idx + rng.uniform(-0.15, 0.15, (n, dim))
    return x, rng.uniform(-speed, speed, (n, dim))


def closest_approach(x, v, dt):
    """(N, N) least distance of every pair over [0, dt] of straight-line motion (exact)."""
    p = x[:, None, :] - x[None, :, :]
    w = v[:, None, :] - v[None, :, :]
    ww = np.einsum("ijk,ijk->ij", w, w)
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.where(ww > 0, np.clip(-np.einsum("ijk,ijk->ij", p, w) / ww, 0.0, dt), 0.0)
    return np.linalg.norm(p + t[..., None] * w, axis=2)


def broken(x, v, dt, d_c=2.0):
    d0 = np.linalg.norm(x[:, None] - x[None, :], axis=2)
    dmin = closest_approach(x, v, dt)
    iu = np.triu_indices(len(x), 1)
    return int(np.sum((d0[iu] >= d_c) & (dmin[iu] < d_c)))


def test_head_on_pair_symmetric():
    x = np.array([[-1.1, 0.0], [1.1, 0.0]])
    v = np.array([[1.0, 0.0], [-1.0, 0.0]])
    out, flags = ftnav.safety_filter(x, v, 0.1, return_flags=True)
    gap = 5.0 * (2.2 - 2.0 * (1 + 1e-6))
    np.testing.assert_allclose(out, [[gap / 2, 0], [-gap / 2, 0]], atol=1e-12)
    assert out.shape == v.shape and out.dtype == np.float64
    assert flags.dtype == np.uint8 and list(flags) == [0, 0]


def test_safe_velocities_unchanged():
    x = 3.0 * np.stack(np.meshgrid(np.arange(10.0), np.arange(10.0)), axis=-1).reshape(-1, 2)
    v = np.random.default_rng(1).uniform(-0.5, 0.5, x.shape)
    np.testing.assert_array_equal(ftnav.safety_filter(x, v, 0.1), v)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("dt", [0.05, 0.5])
def test_certificate_on_dense_configurations(dim, dt):
    x, v = dense(500, dim, seed=dim * 10 + int(dt * 10), speed=3.0)
    assert broken(x, v, dt) > 0  # the desired velocities collide
    out = ftnav.safety_filter(x, v, dt)
    assert broken(x, out, dt) == 0


def test_thread_count_does_not_change_bits():
    x, v = dense(3000, 2, seed=4)
    a = ftnav.safety_filter(x, v, 0.1, threads=1)
    for t in (2, 4, 0):
        np.testing.assert_array_equal(ftnav.safety_filter(x, v, 0.1, threads=t), a)


def test_radius_static_and_obstacles():
    x = np.array([[0.0, 2.6], [5.0, 0.0]])
    v = np.array([[0.0, -3.0], [3.0, 0.0]])
    st = np.array([[0.0, 0.0]])
    out = ftnav.safety_filter(x, v, 0.1, static=st)
    assert out[0, 1] > -3.0
    out2 = ftnav.safety_filter(x, v, 0.1, static=(st, np.array([1.5])))
    assert out2[0, 1] > out[0, 1]  # a wider static agent: slower still
    # a circle of radius 1 at (7, 0): clearance r + d_c - 2r = 1.01 from its edge
    obs = [{"circle": {"center": [7.0, 0.0], "radius": 1.0}}]
    out3 = ftnav.safety_filter(x, v, 0.5, obstacles=obs)
    end = x[1] + 0.5 * out3[1]
    assert np.linalg.norm(end - [7.0, 0.0]) - 1.0 >= 1.01 - 1e-9
    out4 = ftnav.safety_filter(x, v, 0.1, radius=np.array([0.99, 0.5]))
    assert out4.shape == (2, 2)


def test_fallback_flag_where_no_velocity_meets_the_rows():
    # an agent between two static agents, both closer than d_c: v = 0, flag 1
    x = np.array([[0.0, 0.0]])
    out, flags = ftnav.safety_filter(x, np.array([[0.3, 0.2]]), 0.1,
                                     static=np.array([[-1.5, 0.0], [1.5, 0.0]]), return_flags=True)
    np.testing.assert_array_equal(out, [[0.0, 0.0]])
    assert flags.tolist() == [1]


@pytest.mark.parametrize("call, arg", [
    (lambda x, v: ftnav.safety_filter(x.astype(np.float32), v, 0.1), "x"),
    (lambda x, v: ftnav.safety_filter(x.tolist(), v, 0.1), "x"),
    (lambda x, v: ftnav.safety_filter(x[:, :1], v, 0.1), "x"),
    (lambda x, v: ftnav.safety_filter(x, v[:2], 0.1), "v_desired"),
    (lambda x, v: ftnav.safety_filter(x, v.astype(int), 0.1), "v_desired"),
    (lambda x, v: ftnav.safety_filter(np.where(x == x[0, 0], np.nan, x), v, 0.1), "x"),
    (lambda x, v: ftnav.safety_filter(x, v + np.inf, 0.1), "v_desired"),
    (lambda x, v: ftnav.safety_filter(x, v, 0.0), "dt"),
    (lambda x, v: ftnav.safety_filter(x, v, 0.1, d_c=1.9), "d_c"),
    (lambda x, v: ftnav.safety_filter(x, v, 0.1, radius=np.ones(2)), "radius"),
    (lambda x, v: ftnav.safety_filter(x, v, 0.1, radius=-np.ones(3)), "radius"),
    (lambda x, v: ftnav.safety_filter(x, v, 0.1, static=np.ones((2, 3))), "static"),
    (lambda x, v: ftnav.safety_filter(x, v, 0.1, static=(np.ones((2, 2)), np.ones(3))), "static"),
    (lambda x, v: ftnav.safety_filter(x, v, 0.1, obstacles=[{"sphere": {"center": [0, 0], "radius": 1}}]), "obstacles"),
    (lambda x, v: ftnav.safety_filter(x, v, 0.1, obstacles={"circle": 1}), "obstacles"),
])
def test_bad_input_is_a_value_error_naming_the_argument(call, arg):
    x = np.array([[0.0, 0.0], [5.0, 0.0], [0.0, 5.0]])
    v = np.zeros((3, 2))
    with pytest.raises(ValueError, match="safety_filter: " + arg):
        call(x, v)


def test_concurrent_calls_from_threads_agree():
    # the GIL is released during the filter; each call has its own filter and scratch
    import threading
    x, v = dense(20000, 2, seed=8)
    want = ftnav.safety_filter(x, v, 0.1, threads=1)
    got = [None] * 4

    def work(k):
        got[k] = ftnav.safety_filter(x, v, 0.1, threads=1)

    threads = [threading.Thread(target=work, args=(k,)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for g in got:
        np.testing.assert_array_equal(g, want)
