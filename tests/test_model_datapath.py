import numpy as np
import pytest
from hypothesis import given, strategies as st

from fxshade.model import DatapathConfig, evaluate, seed_exact
from fxshade.model.twin import evaluate_fxp


def reference_scalar(cos_code, n_code, config):
    """The datapath written out once more, one input at a time, in Python integers."""
    def requantize(code, from_frac, stage):
        shift = from_frac - stage.fmt.frac_bits
        if shift <= 0:
            return code << -shift
        if stage.rounding.value == "nearest":
            code += 1 << (shift - 1)
        return code >> shift
    one = 1 << config.cos.frac_bits
    d = one - min(max(cos_code, 0), one)
    t_frac = config.cos.frac_bits + config.n.frac_bits + config.squarings
    t = max(0, (1 << t_frac) - d * n_code)
    x = requantize(t, t_frac, config.t)
    frac = config.t.fmt.frac_bits
    for stage in config.squares:
        x = requantize(x * x, 2 * frac, stage)
        frac = stage.fmt.frac_bits
    norm = config.normalization
    if norm.enabled:
        x *= (n_code + config.a_code) * norm.recip_code
        frac += config.n.frac_bits + norm.recip_frac_bits
    return requantize(x, frac, config.out)


SMALL_CONFIGS = [
    DatapathConfig.from_widths(cos_frac=6, n_bits=5, internal_frac=8),
    DatapathConfig.from_widths(cos_frac=6, n_bits=5, internal_frac=7, rounding="truncate"),
    DatapathConfig.from_widths(cos_frac=7, n_bits=6, n_frac=2, t_frac=6, internal_frac=9,
                               squarings=3, out_rounding="truncate"),
    DatapathConfig.from_widths(cos_frac=5, n_bits=5, internal_frac=10, squarings=5,
                               normalization="seed", recip_frac_bits=12),
    DatapathConfig.from_widths(cos_frac=6, n_bits=4, n_frac=1, internal_frac=6, squarings=1,
                               normalization="custom", norm_a=2.5, norm_b=7.25,
                               recip_frac_bits=9, out_frac=4),
    DatapathConfig.from_widths(cos_frac=6, n_bits=5, internal_frac=8, n_const=21),
    DatapathConfig.from_widths(cos_frac=6, n_bits=6, internal_frac=12, squarings=6,
                               normalization="blinn", recip_frac_bits=10, out_frac=20),
]


def every_input(config):
    n_codes = [config.n_const] if config.n_const is not None else config.n.codes()
    cos, n = np.meshgrid(config.cos.codes(), n_codes, indexing="ij")
    return cos.ravel(), n.ravel()


@pytest.mark.parametrize("config", SMALL_CONFIGS, ids=range(len(SMALL_CONFIGS)))
def test_exhaustive_against_fxpmath_and_scalar_reference(config):
    cos, n = every_input(config)
    y = evaluate(cos, n, config)
    assert np.array_equal(y, evaluate_fxp(cos, n, config))
    expected = [reference_scalar(int(c), int(k), config) for c, k in zip(cos, n)]
    assert y.tolist() == expected


def test_object_route_for_wide_configurations():
    config = DatapathConfig.from_widths(internal_frac=40, recip_frac_bits=40,
                                        normalization="seed")
    assert not config.fits_int64
    rng = np.random.default_rng(3)
    cos = rng.integers(60000, 65537, 3000)
    n = rng.integers(0, 1024, 3000)
    y = evaluate(cos, n, config)
    assert y.dtype == np.int64
    assert y.tolist() == [reference_scalar(int(c), int(k), config) for c, k in zip(cos, n)]
    with pytest.raises(ValueError, match="twin is exact only for intermediates of at most 53"):
        evaluate_fxp(cos, n, config)


@st.composite
def configs(draw, max_bits=53):
    squarings = draw(st.integers(1, 6))
    cos_frac = draw(st.integers(2, 16))
    n_bits = draw(st.integers(1, 10))
    n_frac = draw(st.integers(0, min(3, n_bits)))
    normalization = draw(st.sampled_from(["none", "seed", "blinn", "custom"]))
    kwargs = {}
    if normalization == "custom":
        kwargs = {"norm_a": draw(st.integers(0, 40)) / (1 << n_frac),
                  "norm_b": draw(st.floats(0.5, 100.0))}
    config = DatapathConfig.from_widths(
        cos_frac=cos_frac, n_bits=n_bits, n_frac=n_frac, squarings=squarings,
        t_frac=draw(st.one_of(st.none(), st.integers(1, 24))),
        internal_frac=draw(st.integers(1, 24)),
        rounding=draw(st.sampled_from(["nearest", "truncate"])),
        out_rounding=draw(st.sampled_from(["nearest", "truncate"])),
        out_frac=draw(st.integers(0, 20)), normalization=normalization,
        recip_frac_bits=draw(st.integers(7, 20)), **kwargs)
    return config


@given(configs(), st.integers(0, 2 ** 32))
def test_random_configurations_against_fxpmath(config, seed):
    if config.max_intermediate_bits > 53:
        config = config.replace(normalization=type(config.normalization)())
    rng = np.random.default_rng(seed)
    cos = rng.integers(config.cos.min_code, config.cos.max_code, 2000, endpoint=True)
    lit = config.cos.one - rng.integers(0, max(1, config.cos.one >> 4), 2000)
    cos = np.concatenate([cos, lit])
    n = rng.integers(0, config.n.max_code, len(cos), endpoint=True)
    assert np.array_equal(evaluate(cos, n, config), evaluate_fxp(cos, n, config))


def test_chunks_and_threads_do_not_change_results():
    config = DatapathConfig()
    rng = np.random.default_rng(0)
    cos = rng.integers(config.cos.min_code, config.cos.max_code, 600_001, endpoint=True)
    n = rng.integers(0, 1024, cos.size)
    one = evaluate(cos, n, config, threads=1)
    assert np.array_equal(one, evaluate(cos, n, config, threads=3))
    assert np.array_equal(one[:1000], evaluate_fxp(cos[:1000], n[:1000], config))


def test_broadcasting_and_scalars():
    config = DatapathConfig()
    cos = np.arange(60000, 65537, 7).reshape(-1, 1)
    n = np.array([[1, 64, 1023]])
    y = evaluate(cos, n, config)
    assert y.shape == (cos.shape[0], 3)
    assert np.array_equal(y[:, 1], evaluate(cos[:, 0], 64, config))
    assert evaluate(65536, 10, config).shape == ()
    assert evaluate(np.zeros((0, 3), dtype=np.int32), 3).shape == (0, 3)


def test_corners():
    config = DatapathConfig()
    one = config.cos.one
    assert evaluate(one, np.arange(1024), config).tolist() == [one] * 1024
    # Every code above 1.0 clamps to 1.0, every code below 0 to 0.
    above = np.arange(one, config.cos.max_code + 1)
    assert (evaluate(above, 100, config) == evaluate(one, 100, config)).all()
    below = np.arange(config.cos.min_code, 1)
    assert (evaluate(below, 15, config) == evaluate(0, 15, config)).all()
    assert evaluate(0, 1, config) == round(0.9375 ** 16 * one) and evaluate(0, 16, config) == 0
    # n = 0: the lobe is 1 everywhere.
    assert (evaluate(config.cos.codes(), 0, config) == one).all()


@given(st.integers(-(1 << 17), (1 << 17) - 1), st.integers(-(1 << 17), (1 << 17) - 1),
       st.integers(0, 1023), st.integers(0, 1023))
def test_monotone(c1, c2, n1, n2):
    config = DatapathConfig()
    c1, c2 = sorted((c1, c2))
    n1, n2 = sorted((n1, n2))
    assert evaluate(c1, n1, config) <= evaluate(c2, n1, config)
    assert evaluate(c1, n1, config) >= evaluate(c1, n2, config)


@given(configs())
def test_one_at_cos_one_and_zero_beyond_the_lobe(config):
    if config.normalization.enabled:
        config = config.replace(normalization=type(config.normalization)())
    n = config.n.codes()
    assert (evaluate(config.cos.one, n, config) == config.out.fmt.one).all()
    # y = 0 exactly wherever (1 - c) n >= g.
    cos = config.cos.codes()[:, None]
    d = config.cos.to_float(config.cos.one - np.clip(cos, 0, config.cos.one))
    dark = d * config.n.to_float(n[None, :]) >= config.exponent
    y = evaluate(cos, n[None, :], config)
    assert (y[dark] == 0).all()


def test_error_against_exact_is_small_for_default():
    config = DatapathConfig()
    rng = np.random.default_rng(5)
    cos = rng.integers(50000, 65537, 100_000)
    n = rng.integers(0, 1024, cos.size)
    y = config.out.fmt.to_float(evaluate(cos, n, config))
    assert np.abs(y - seed_exact(cos, n, config)).max() < config.out.fmt.lsb


@pytest.mark.parametrize("cos, n, error, message", [
    (np.array([0.5]), 3, TypeError, "cos_code must be an array of integer codes"),
    (np.array([True]), 3, TypeError, "dtype bool"),
    (5, np.array([1.0]), TypeError, "n_code must be an array of integer codes"),
    (1 << 17, 3, ValueError, "cos_code must lie in \\[-131072, 131071\\] for s18.16"),
    (5, 1024, ValueError, "n_code must lie in \\[0, 1023\\] for u10.0, but holds 1024"),
    (5, -1, ValueError, "n_code must lie in"),
    (np.zeros(3, dtype=np.int64), np.zeros(4, dtype=np.int64), ValueError,
     "shape \\(3,\\) and n_code of shape \\(4,\\) do not broadcast"),
    (np.zeros(3, dtype=np.int64), None, ValueError, "n_code is required"),
])
def test_bad_inputs(cos, n, error, message):
    with pytest.raises(error, match=message):
        evaluate(cos, n)


def test_bad_input_late_in_a_long_array():
    cos = np.full(1 << 20, 65536, dtype=np.int64)
    cos[-1] = 1 << 20
    with pytest.raises(ValueError, match="but holds 1048576"):
        evaluate(cos, 5)


def test_n_const():
    config = DatapathConfig.from_widths(n_const=64)
    assert evaluate(60000, None, config) == evaluate(60000, 64, DatapathConfig())
    assert evaluate(60000, 64, config) == evaluate(60000, None, config)
    with pytest.raises(ValueError, match="n_code must equal n_const = 64"):
        evaluate(60000, 63, config)


def test_bad_config_and_threads():
    with pytest.raises(TypeError, match="config must be a DatapathConfig"):
        evaluate(1, 1, {"cos": 3})
    with pytest.raises(ValueError, match="threads must be an int >= 1"):
        evaluate(1, 1, threads=0)


@pytest.mark.parametrize("kwargs", [
    dict(normalization="seed", internal_frac=28),
    dict(normalization="blinn", internal_frac=30, rounding="truncate"),
    dict(normalization="custom", norm_a=3.0, norm_b=17.0, internal_frac=26,
         out_rounding="truncate", recip_frac_bits=40),
])
def test_split_normalization_route(kwargs):
    from fxshade.model.datapath import _recip_split
    config = DatapathConfig.from_widths(**kwargs)
    assert not config.fits_int64 and _recip_split(config) is not None
    rng = np.random.default_rng(7)
    cos = np.concatenate([rng.integers(55000, 65537, 4000), [65536, 0, -5, 70000]])
    n = np.concatenate([rng.integers(0, 1024, 4000), [1023, 1023, 0, 1]])
    y = evaluate(cos, n, config)
    assert y.tolist() == [reference_scalar(int(c), int(k), config) for c, k in zip(cos, n)]


@pytest.mark.parametrize("config", [DatapathConfig(), DatapathConfig.from_widths(internal_frac=40)],
                         ids=["uint64", "python-int"])
def test_a_single_value_broadcasts_over_many_chunks(config):
    size = 3 * 65536 + 17
    n = np.arange(size) % 1024
    cos = np.arange(size) % 65537
    assert np.array_equal(evaluate(65000, n, config), evaluate(np.full(size, 65000), n, config))
    assert np.array_equal(evaluate(cos, 9, config), evaluate(cos, np.full(size, 9), config))
    assert np.array_equal(seed_exact(65000, n, config),
                          seed_exact(np.full(size, 65000), n, config))
    assert np.array_equal(seed_exact(cos, 9, config), seed_exact(cos, np.full(size, 9), config))
