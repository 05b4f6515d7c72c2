import json

import pytest

from fxshade.model import DatapathConfig, FixedFormat, Normalization, Rounding, Stage


def test_default():
    config = DatapathConfig()
    assert str(config.cos) == "s18.16" and str(config.n) == "u10.0"
    assert str(config.out.fmt) == "u17.16"
    assert config.squarings == 4 and config.exponent == 16
    assert config.fits_int64
    formats = config.intermediate_formats()
    assert str(formats["d"]) == "u17.16" and str(formats["t_full"]) == "u21.20"
    assert str(formats["m"]) == "u26.16"
    assert str(formats["square0_full"]) == "u41.40"
    assert config.max_out_code == 1 << 16


def test_json_round_trip_is_deterministic(tmp_path):
    config = DatapathConfig.from_widths(internal_frac=19, rounding="truncate",
                                        normalization="seed", n_bits=8, n_frac=2,
                                        squarings=5, n_const=77)
    text = config.to_json()
    assert DatapathConfig.from_json(text) == config
    assert text == DatapathConfig.from_json(text).to_json()
    assert text.endswith("\n") and json.loads(text)["n_const"] == 77
    config.save(tmp_path / "c.json")
    assert DatapathConfig.load(tmp_path / "c.json") == config


def test_from_dict_defaults_and_unknown_keys():
    assert DatapathConfig.from_dict({}) == DatapathConfig()
    with pytest.raises(ValueError, match="unknown configuration keys \\['widht'\\]"):
        DatapathConfig.from_dict({"widht": 3})
    with pytest.raises(ValueError, match="not valid JSON"):
        DatapathConfig.from_json("{")


def test_normalization_needs_output_integer_bits():
    config = DatapathConfig.from_widths(normalization="seed")
    # (1023 + 6) / 24.55 = 41.9: six integer bits.
    assert config.out.fmt.int_bits == 6
    with pytest.raises(ValueError, match="out.word_bits must be at least 22 to hold the "
                                         "largest output 41.9"):
        config.replace(out=Stage(FixedFormat(False, 17, 16)))


@pytest.mark.parametrize("changes, message", [
    ({"cos": FixedFormat(True, 17, 16)}, "cos must hold 1.0: cos.word_bits must be at least"),
    ({"n": FixedFormat(True, 10, 0)}, "n.signed must be False"),
    ({"t": Stage(FixedFormat(False, 20, 20))}, "t must hold 1.0: t.word_bits must be at "
                                               "least t.frac_bits \\+ 1 = 21"),
    ({"squares": ()}, "squares must have 1 to 6 stages"),
    ({"squares": (Stage(FixedFormat(False, 9, 8)),) * 7}, "squares must have 1 to 6"),
    ({"squares": (Stage(FixedFormat(False, 9, 0)),)}, "squares\\[0\\].frac_bits must be at "
                                                      "least 1"),
    ({"out": Stage(FixedFormat(True, 17, 15))}, "out.signed must be False"),
    ({"out": Stage(FixedFormat(False, 16, 16))}, "out.word_bits must be at least 17"),
    ({"n_const": 1024}, "n_const must be an int code in \\[0, 1023\\]"),
    ({"n_const": 3.0}, "n_const must be an int code"),
    ({"normalization": Normalization("custom", a=0.5, b=3.0)},
     "normalization.a = 0.5 must be a multiple of the n LSB"),
])
def test_impossible_configurations(changes, message):
    with pytest.raises(ValueError, match=message):
        DatapathConfig().replace(**changes)


@pytest.mark.parametrize("kwargs, message", [
    ({"kind": "gauss"}, "normalization.kind must be one of"),
    ({"kind": "custom", "a": 1.0}, "needs both a and b"),
    ({"kind": "custom", "a": 1.0, "b": 0.0}, "normalization.b must be > 0"),
    ({"kind": "custom", "a": -1.0, "b": 2.0}, "normalization.a must be >= 0"),
    ({"kind": "custom", "a": float("nan"), "b": 2.0}, "normalization.a must be a finite"),
    ({"kind": "seed", "b": 24.0}, "normalization.b is fixed at 24.55"),
    ({"kind": "seed", "recip_frac_bits": 0}, "recip_frac_bits must be an int in \\[1, 64\\]"),
    ({"kind": "seed", "recip_frac_bits": 3}, "recip_frac_bits must be at least 4 for "
                                             "B = 24.55: with 3, 1/B rounds to 0"),
])
def test_bad_normalization(kwargs, message):
    with pytest.raises(ValueError, match=message):
        Normalization(**kwargs)


def test_normalization_constant():
    norm = Normalization("seed", recip_frac_bits=32)
    assert norm.recip_code == round(2 ** 32 / 24.55)
    assert Normalization.from_dict(norm.to_dict()) == norm


@pytest.mark.parametrize("kwargs, message", [
    ({"cos_frac": 0}, "cos_frac must lie in"),
    ({"squarings": 7}, "squarings must lie in \\[1, 6\\]"),
    ({"n_frac": 11}, "n_frac must lie in \\[0, n_bits=10\\]"),
    ({"rounding": "down"}, "rounding must be one of"),
    ({"internal_frac": 0}, "internal_frac must lie in"),
])
def test_bad_widths(kwargs, message):
    with pytest.raises(ValueError, match=message):
        DatapathConfig.from_widths(**kwargs)


def test_wide_configuration_leaves_int64():
    config = DatapathConfig.from_widths(internal_frac=40)
    assert not config.fits_int64 and config.max_intermediate_bits == 82


def test_stage_rounding_parsed():
    assert Stage(FixedFormat(False, 3, 2), "truncate").rounding is Rounding.TRUNCATE


def test_multiplications_inventory():
    from fxshade.model import Multiplication
    default = DatapathConfig()
    assert default.multiplications() == (
        Multiplication("mul_n", 17, 10), Multiplication("mul_square0", 21, 21, square=True),
        *(Multiplication(f"mul_square{i}", 23, 23, square=True) for i in (1, 2, 3)))
    assert all(mul.variable for mul in default.multiplications())

    runtime = DatapathConfig.from_widths(normalization="seed")
    recip = runtime.normalization.recip_code
    # n + 6 for n up to 1023: 11 bits; the constant 1/B multiplies the exact 23 + 11 bits.
    assert [(m.name, m.a_width, m.b_width, m.constant) for m in runtime.multiplications()][4:] \
        == [("mul_square3", 23, 23, None), ("mul_factor", 23, 11, None),
            ("mul_recip", 34, recip.bit_length(), recip)]

    fixed = runtime.replace(n_const=64)
    muls = fixed.multiplications()
    assert [m.name for m in muls] == ["mul_n"] + [f"mul_square{i}" for i in range(4)] + \
        ["mul_factor", "mul_recip"]
    assert (muls[0].constant, muls[0].b_width) == (64, 7)
    assert (muls[5].constant, muls[5].a_width, muls[5].b_width) == (70, 23, 7)
    assert muls[6].a_width == muls[5].product_width == 30
    assert [m.name for m in muls if m.variable] == [f"mul_square{i}" for i in range(4)]


def test_registered_stall_is_a_validated_pipeline_option():
    from fxshade.model import Pipeline
    assert Pipeline().registered_stall is False
    assert Pipeline(registered_stall=True).to_dict()["registered_stall"] is True
    with pytest.raises(ValueError, match="pipeline.registered_stall must be a bool, not 1"):
        Pipeline(registered_stall=1)
    # A configuration written before the option existed loads with it off; one with it on
    # round-trips through JSON.
    old = DatapathConfig().to_dict()
    del old["pipeline"]["registered_stall"]
    assert DatapathConfig.from_dict(old) == DatapathConfig()
    config = DatapathConfig(pipeline=Pipeline(registered_stall=True))
    assert DatapathConfig.from_json(config.to_json()) == config
    # It changes the RTL only: the model and the widths are the same.
    assert config.multiplications() == DatapathConfig().multiplications()


def test_summary_words_every_choice():
    from fxshade.model import Pipeline
    assert DatapathConfig().summary() == ("cos s18.16 / n u10.0 / out u17.16, internal 22 bits "
                                          "nearest, exact t, no normalization")
    config = DatapathConfig.from_widths(
        internal_frac=19, rounding="truncate", out_rounding="nearest", normalization="seed",
        n_bits=8, n_frac=2, squarings=5, n_const=77, t_frac=12,
        pipeline=Pipeline(multiplier="ecp5", mul_input_regs=1, registered_stall=True))
    assert config.summary() == (
        "cos s18.16 / n u8.2 fixed at 19.25 / out u17.16 nearest, 5 squarings (g = 32), "
        "internal 19 bits truncate, t 12 bits truncate, seed normalization (n + 6)/24.55; "
        "RTL: ecp5 multipliers, +1 registers before each multiplier, registered stall")
    mixed = DatapathConfig().replace(squares=(
        Stage(FixedFormat(False, 23, 22)), Stage(FixedFormat(False, 19, 18), "truncate")))
    assert "2 squarings (g = 4), internal 22/18 bits nearest/truncate" in mixed.summary()
    assert "out u17.16 nearest" in mixed.summary()
    custom = DatapathConfig.from_widths(normalization="custom", norm_a=3, norm_b=12.5)
    assert custom.summary().endswith(", normalization (n + 3)/12.5")
    # One line, far shorter than the JSON it stands for.
    assert "\n" not in config.summary() and len(config.summary()) < len(config.to_json()) / 4


def test_lighting_summary_words_every_stage():
    from fxshade.model.lighting import LightingConfig
    config = LightingConfig(lights=3, rsqrt_steps=(16, 24), normalization="none",
                            colour_bits=10, n_max=1000)
    assert config.summary() == (
        "3 lights, N s16.14 (|N| 0.5 to 1), L and H s16.14, colour 10 bits, n 1 to 1000, "
        "dot 17 bits, rsqrt table 10 index bits x 12 fraction bits + Newton 16/24 bits; "
        "lobe: " + config.lobe.summary())
    assert config.lobe.summary().startswith("cos s20.18 / n u10.0 / out u17.16")
    no_newton = LightingConfig(rsqrt_steps=(), table_frac=16).summary()
    assert no_newton.startswith("1 light, ") and "x 16 fraction bits, no Newton step; lobe: " \
        in no_newton
