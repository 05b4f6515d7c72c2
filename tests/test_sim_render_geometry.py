import numpy as np
import pytest

from fxshade.model.lighting import LightingConfig
from fxshade.sim.render.gbuffer import GBuffer, check_size, mesh_gbuffer, normal_codes, \
    scene_gbuffer
from fxshade.sim.render.meshes import sphere_mesh, terrain_mesh, torus_mesh
from fxshade.sim.render.raster import fit_to_screen, rasterize


def test_sphere_vertex_normals_are_the_analytic_normals():
    mesh = sphere_mesh(8, 12)
    assert np.allclose(np.linalg.norm(mesh.positions, axis=1), 1)
    assert np.allclose(mesh.normals, mesh.positions)
    # The triangles' area approaches the sphere's (the pole rows' triangles are degenerate).
    a, b, c = (mesh.positions[mesh.triangles[:, k]] for k in range(3))
    area = np.linalg.norm(np.cross(b - a, c - a), axis=1).sum() / 2
    assert 0.85 * 4 * np.pi < area < 4 * np.pi


def test_torus_vertex_normals_point_away_from_the_tube_centre():
    mesh = torus_mesh(rings=16, sides=8, tilt=0.0)
    assert np.allclose(np.linalg.norm(mesh.normals, axis=1), 1)
    # Without the tilt, the tube centre lies at distance `major` in the plane of the axis.
    inverse = np.linalg.inv(np.array([[np.cos(np.radians(20)), 0, np.sin(np.radians(20))],
                                      [0, 1, 0],
                                      [-np.sin(np.radians(20)), 0, np.cos(np.radians(20))]]))
    p = mesh.positions @ inverse.T
    centre = p * [1, 0, 1]
    centre = centre / np.linalg.norm(centre, axis=1, keepdims=True)
    assert np.allclose(p - centre, 0.4 * (mesh.normals @ inverse.T))


def test_rasterize_interpolates_barycentrically_and_keeps_the_nearest():
    screen = np.array([[0.0, 0.0, 0.0], [8.0, 0.0, 0.0], [0.0, 8.0, 0.0],
                       [0.0, 0.0, 1.0], [8.0, 0.0, 1.0], [0.0, 8.0, 1.0]])
    attributes = np.array([[1.0], [0.0], [0.0], [5.0], [5.0], [5.0]])
    values, mask = rasterize(screen, np.array([[0, 1, 2]]), attributes[:3], 8)
    # Pixel (row 1, col 2): centre (2.5, 1.5); weight of vertex 0 = 1 - (2.5 + 1.5) / 8.
    assert mask[1, 2] and values[1, 2, 0] == pytest.approx(0.5)
    assert not mask[7, 7] and values[7, 7, 0] == 0
    assert mask.sum() == sum(1 for r in range(8) for c in range(8) if r + c + 1 <= 8)
    # A nearer copy (depth 1) wins wherever both cover, whichever comes first.
    for order in ([[0, 1, 2], [3, 4, 5]], [[3, 4, 5], [0, 1, 2]]):
        values, mask = rasterize(screen, np.array(order), attributes, 8)
        assert np.all(values[mask] == 5)


def test_sphere_gbuffer_normals_mask_and_lengths():
    size = 64
    gbuffer = mesh_gbuffer(sphere_mesh(8, 16), size)
    normals, mask = gbuffer.normals, gbuffer.mask
    screen = fit_to_screen(sphere_mesh(8, 16).positions, size)
    radius = size * 0.9 / 2
    rows, cols = np.mgrid[0:size, 0:size] + 0.5
    x, y = (cols - size / 2) / radius, (size / 2 - rows) / radius
    r = np.hypot(x, y)
    # The polygon lies inside the circle and covers it to within its flattening.
    assert not mask[r > 1 + 1 / radius].any()
    assert mask[r < np.cos(np.pi / 8) - 1 / radius].all()
    assert np.isclose(screen[:, 0].max() - screen[:, 0].min(), 2 * radius)
    # Interpolated normals are shorter than 1 inside triangles and close to the analytic one.
    length = gbuffer.lengths[mask]
    assert length.max() < 1 and length.min() > np.cos(np.pi / 8) ** 2
    analytic = np.stack([x, y, np.sqrt(np.clip(1 - r * r, 0, 1))], -1)[mask & (r < 0.9)]
    got = normals[mask & (r < 0.9)]
    cos = np.sum(analytic * got, axis=1) / np.linalg.norm(got, axis=1)
    assert cos.min() > 0.99
    assert np.all(normals[~mask] == 0)


def test_builtin_scene_gbuffers_are_cached_and_read_only():
    first = scene_gbuffer("torus", 32)
    assert scene_gbuffer("torus", 32) is first
    assert first.mask.any() and not first.normals.flags.writeable
    terrain = scene_gbuffer("terrain", 32)
    assert terrain.mask.mean() > 0.3
    assert np.all(terrain.lengths[terrain.mask] <= 1 + 1e-12)
    with pytest.raises(ValueError, match="scene must be one of sphere, torus, terrain"):
        scene_gbuffer("cube", 32)
    with pytest.raises(ValueError, match=r"size must be an int in \[8, 4096\], not 7"):
        check_size(7)


def test_terrain_normals_follow_the_heights():
    mesh = terrain_mesh(tilt=0.0, step=8)
    assert np.allclose(np.linalg.norm(mesh.normals, axis=1), 1)
    assert (mesh.normals[:, 2] > 0).all() and mesh.normals[:, 2].min() < 0.99


def test_normal_codes_rescale_out_of_range_lengths_and_drop_zero():
    config = LightingConfig()
    direction = np.array([0.6, 0.0, 0.8])
    lengths = [0.3, 1.2, 0.0, 0.75, config.length_max, config.length_min]
    normals = np.zeros((2, 4, 3))
    for index, length in enumerate(lengths):
        normals.reshape(-1, 3)[index] = direction * length
    mask = np.zeros((2, 4), dtype=bool)
    mask.reshape(-1)[:6] = True
    codes = normal_codes(GBuffer(normals, mask), config)
    assert (codes.rescaled_short, codes.rescaled_long, codes.dropped) == (1, 1, 1)
    assert list(codes.pixels) == [0, 1, 3, 4, 5]
    x = (codes.codes ** 2).sum(axis=1)
    assert (x >= config.rsqrt.x_min_code).all() and (x <= config.rsqrt.x_max_code).all()
    got = np.sqrt(x) * config.normal_format.lsb
    assert got == pytest.approx([0.5, 1.0, 0.75, 1.0, 0.5], abs=2 * config.normal_format.lsb)


def test_quantization_never_pushes_a_length_out_of_range():
    config = LightingConfig(normal_frac=6)
    rng = np.random.default_rng(3)
    directions = rng.normal(size=(4000, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    ends = np.where(np.arange(4000) % 2 == 0, config.length_max, config.length_min)
    normals = (directions * ends[:, None]).reshape(40, 100, 3)
    codes = normal_codes(GBuffer(normals, np.ones((40, 100), dtype=bool)), config)
    x = (codes.codes ** 2).sum(axis=1)
    assert (x <= config.rsqrt.x_max_code).all() and (x >= config.rsqrt.x_min_code).all()
    # Plain rounding would have left the range for some of them.
    plain = np.rint(normals.reshape(-1, 3) / config.normal_format.lsb).astype(np.int64)
    plain_x = (plain ** 2).sum(axis=1)
    assert ((plain_x > config.rsqrt.x_max_code) | (plain_x < config.rsqrt.x_min_code)).any()
    assert codes.rescaled_short == codes.rescaled_long == 0
