"""Several and moving obstacles: clearances, first-hit sensing with occlusion, moving fit."""

import numpy as np
import pytest

from armkit.world.clearance import link_clearances, obstacles_link_clearances
from armkit.world.kinematics import chain_points
from armkit.world.sensor import ProximitySensor, empty_memory, estimate_obstacle, ray_table
from armkit.world.sensor_kernel import (
    MOTION_SIZE,
    estimate_moving_obstacle,
    sense_and_remember,
    sense_and_remember_many,
)


def _discs(rng, m, K):
    centers = rng.uniform(-2.5, 2.5, (m, K, 2))
    radii = rng.uniform(0.1, 0.3, (m, K))
    return centers, radii


def test_clearance_to_k_obstacles_matches_dense_sampling():
    """The minimum over links x obstacles equals the dense-sampled skeleton distance."""
    rng = np.random.default_rng(0)
    m, K, lengths = 20, 4, np.ones(3)
    q = rng.uniform(-np.pi, np.pi, (m, 3))
    P = chain_points(q, lengths)
    centers, radii = _discs(rng, m, K)
    links = obstacles_link_clearances(P, centers, radii)
    assert links.H.shape == (m, K * 3) and links.gradient.shape == (m, K * 3, 3)
    s = np.linspace(0.0, 1.0, 1001)
    dense = P[:, :-1, None, :] + s[:, None] * (P[:, 1:, None, :] - P[:, :-1, None, :])
    dense = dense.reshape(m, -1, 2)                                     # (m, 3 * 1001, 2)
    gap = (np.linalg.norm(dense[:, :, None, :] - centers[:, None, :, :], axis=-1)
           - radii[:, None, :])
    np.testing.assert_allclose(links.H.min(axis=-1), gap.min(axis=(1, 2)), atol=1e-3)
    # entry j n + k is link k against obstacle j
    for j in range(K):
        one = link_clearances(P, centers[:, j], radii[:, j])
        np.testing.assert_array_equal(links.H[:, 3 * j:3 * j + 3], one.H)
        np.testing.assert_array_equal(links.gradient[:, 3 * j:3 * j + 3], one.gradient)


def test_rate_is_the_clearance_change_of_a_moving_obstacle():
    """The rate is dH_k/dt for obstacles moving at velocity v (central differences)."""
    rng = np.random.default_rng(1)
    m, K = 20, 2
    P = chain_points(rng.uniform(-np.pi, np.pi, (m, 3)), np.ones(3))
    centers, radii = _discs(rng, m, K)
    v = rng.normal(size=(m, K, 2))
    links = obstacles_link_clearances(P, centers, radii, velocity=v)
    h = 1e-6
    ahead = obstacles_link_clearances(P, centers + h * v, radii).H
    behind = obstacles_link_clearances(P, centers - h * v, radii).H
    assert links.rate is not None
    np.testing.assert_allclose(links.rate, (ahead - behind) / (2 * h), atol=1e-5)


def _brute_force_first_hits(sensor, origin, centers, radii):
    """Every ray against every disc: (ray, nearest t, its obstacle) of the rays that hit."""
    ux, uy = ray_table(sensor.rays)
    d = centers - origin                                                  # (K, 2)
    along = d[:, 0, None] * ux + d[:, 1, None] * uy                       # (K, rays)
    disc = radii[:, None] ** 2 - (np.sum(d * d, axis=-1)[:, None] - along ** 2)
    t = np.where((disc >= 0) & (along > 0) & (radii[:, None] > 0),
                 along - np.sqrt(np.maximum(disc, 0)), np.inf)
    t = np.where(t <= sensor.range, t, np.inf)
    best = t.argmin(axis=0)
    nearest = t[best, np.arange(sensor.rays)]
    hit = np.isfinite(nearest)
    return np.nonzero(hit)[0], nearest[hit], best[hit]


def test_the_sensor_returns_the_first_hit_over_all_obstacles():
    """Occlusion: each ray's point is its nearest intersection with any disc, labelled."""
    sensor = ProximitySensor(range=1.5, rays=360)
    rng = np.random.default_rng(2)
    m, K = 30, 5
    origin = rng.uniform(-0.3, 0.3, (m, 2))
    centers = origin[:, None, :] + rng.uniform(-1.4, 1.4, (m, K, 2))
    radii = rng.uniform(0.1, 0.35, (m, K))
    radii[0] = (0.2, 0.2, 0.2, 0.0, 0.0)                    # a row of three: two occluded
    centers[0, :3] = origin[0] + np.array([[0.5, 0.0], [1.0, 0.0], [1.3, 0.05]])
    outside = np.linalg.norm(centers - origin[:, None], axis=-1) > radii
    radii = np.where(outside, radii, 0.0)                   # no sensor inside a disc
    memory = empty_memory((m, K))
    readings, labels = sense_and_remember_many(sensor, origin, centers, radii, memory,
                                               readings=True)
    for i in range(m):
        rays, t, owner = _brute_force_first_hits(sensor, origin[i], centers[i], radii[i])
        got = readings.hit[i]
        order = np.argsort(readings.ray[i][got])
        np.testing.assert_array_equal(readings.ray[i][got][order], rays)
        np.testing.assert_array_equal(labels[i][got][order], owner)
        dist = np.linalg.norm(readings.points[i][got][order] - origin[i], axis=-1)
        np.testing.assert_allclose(dist, t, atol=1e-12)
        # each obstacle's memory holds exactly its labelled points
        np.testing.assert_array_equal(memory[i, :, 2], np.bincount(owner, minlength=K))
    assert memory[0, 1, 2] == 0 and memory[0, 2, 2] == 0 and memory[0, 0, 2] > 0


def test_one_obstacle_gives_the_one_obstacle_memory_bit_for_bit():
    """K = 1: the many-obstacle read adds exactly what the single read adds (noise too)."""
    sensor = ProximitySensor(range=1.5, rays=120, noise=0.01)
    rng = np.random.default_rng(3)
    m = 50
    origin = rng.uniform(-1, 1, (m, 2))
    center = origin + rng.uniform(-1.5, 1.5, (m, 2))
    radius = rng.uniform(0.1, 0.3, m)
    keys = np.arange(m, dtype=np.uint64) * np.uint64(7919)
    single, many = empty_memory((m,)), empty_memory((m, 1))
    sense_and_remember(sensor, origin, center, radius, single, counters=(keys, 5))
    sense_and_remember_many(sensor, origin, center[:, None], radius[:, None], many,
                            counters=(keys, 5))
    assert single[:, 2].sum() > 0
    np.testing.assert_array_equal(many[:, 0], single)


@pytest.mark.parametrize("speed", [0.0, 0.3])
def test_the_moving_fit_recovers_centre_and_velocity_exactly_without_noise(speed):
    """Noise-free points of a moving (or still) circle over >= 3 sample times fit it exactly.

    Before that the static fit stands in (moving_fit False, velocity 0).
    """
    sensor = ProximitySensor(range=2.0, rays=180)
    rng = np.random.default_rng(4)
    m = 8
    c0 = rng.uniform(-0.5, 0.5, (m, 1, 2)) + np.array([1.2, 0.4])
    angle = rng.uniform(0, 2 * np.pi, m)
    v = speed * np.stack((np.cos(angle), np.sin(angle)), -1)[:, None, :]
    R = rng.uniform(0.1, 0.3, (m, 1))
    memory, motion = empty_memory((m, 1)), np.zeros((m, 1, MOTION_SIZE))
    for k in range(5):
        t = 0.4 * k
        origin = np.column_stack((0.05 * k * np.ones(m), -0.1 * k * np.ones(m)))
        sense_and_remember_many(sensor, origin, c0 + v * t, R, memory, motion=motion, time=t)
        fit = estimate_moving_obstacle(memory, motion, t, radius_bound=0.3, speed_bound=1.0)
        if k < 2:
            assert not fit.moving_fit.any() and np.all(fit.velocity == 0)
            static = estimate_obstacle(memory, 0.3)
            np.testing.assert_array_equal(fit.center, static.center)
            continue
        assert fit.moving_fit.all()
        np.testing.assert_allclose(fit.center, c0 + v * t, atol=1e-9)
        np.testing.assert_allclose(fit.velocity, v, atol=1e-9)
        np.testing.assert_allclose(fit.radius, R, atol=1e-9)


def test_the_moving_fit_clips_the_speed_to_its_bound():
    """An estimated speed above the known bound is scaled down to it (direction kept)."""
    sensor = ProximitySensor(range=2.0, rays=180)
    c0, v, R = np.array([[[1.0, 0.2]]]), np.array([[[0.6, -0.8]]]), np.array([[0.2]])
    memory, motion = empty_memory((1, 1)), np.zeros((1, 1, MOTION_SIZE))
    for k in range(4):
        sense_and_remember_many(sensor, np.zeros((1, 2)), c0 + v * 0.1 * k, R, memory,
                                motion=motion, time=0.1 * k)
    fit = estimate_moving_obstacle(memory, motion, 0.0, radius_bound=0.3, speed_bound=0.5)
    np.testing.assert_allclose(fit.velocity, 0.5 * v, atol=1e-9)
    np.testing.assert_allclose(fit.center, c0, atol=1e-9)
