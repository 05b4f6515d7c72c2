import numpy as np
import pytest
from fxpmath import Fxp

from fxshade.model import FixedFormat, Rounding, check_codes, requantize


def test_ranges():
    fmt = FixedFormat(True, 18, 16)
    assert (fmt.min_code, fmt.max_code, fmt.one) == (-(1 << 17), (1 << 17) - 1, 1 << 16)
    assert fmt.int_bits == 1 and fmt.min_value == -2.0
    unsigned = FixedFormat(False, 17, 16)
    assert (unsigned.min_code, unsigned.max_code) == (0, (1 << 17) - 1)
    assert str(fmt) == "s18.16" and str(unsigned) == "u17.16"


@pytest.mark.parametrize("args, message", [
    ((True, 1, 0), "word_bits must lie in \\[2, 1024\\]"),
    ((False, 0, 0), "word_bits must lie in \\[1, 1024\\]"),
    ((False, 8, 9), "frac_bits must lie in \\[0, word_bits=8\\]"),
    ((False, 8, -1), "frac_bits"),
])
def test_bad_formats(args, message):
    with pytest.raises(ValueError, match=message):
        FixedFormat(*args)


def test_bad_format_types():
    with pytest.raises(TypeError, match="word_bits must be an int"):
        FixedFormat(False, 8.0, 2)
    with pytest.raises(TypeError, match="signed must be a bool"):
        FixedFormat(1, 8, 2)


def test_quantize_rounding_and_saturation():
    fmt = FixedFormat(True, 8, 4)
    assert fmt.quantize([0.03, 0.032, -0.03], "nearest").tolist() == [0, 1, 0]
    assert fmt.quantize([0.99 / 16, -0.01], "truncate").tolist() == [0, -1]
    assert fmt.quantize([100.0, -100.0]).tolist() == [127, -128]
    with pytest.raises(ValueError, match="value must lie in"):
        fmt.quantize(100.0, saturate=False)
    with pytest.raises(ValueError, match="cos must not be NaN"):
        fmt.quantize([0.5, np.nan], name="cos")
    with pytest.raises(ValueError, match="rounding must be one of"):
        fmt.quantize(0.5, "up")


def test_quantize_round_trip_every_code():
    fmt = FixedFormat(True, 12, 7)
    codes = fmt.codes()
    assert np.array_equal(fmt.quantize(fmt.to_float(codes), saturate=False), codes)


def test_check_codes():
    fmt = FixedFormat(False, 4, 0)
    assert check_codes(np.array([0, 15], dtype=np.uint8), fmt, "x").dtype == np.int64
    with pytest.raises(TypeError, match="x must be an array of integer codes"):
        check_codes(np.array([1.0]), fmt, "x")
    with pytest.raises(TypeError, match="dtype bool"):
        check_codes(np.array([True]), fmt, "x")
    with pytest.raises(ValueError, match=r"x must lie in \[0, 15\] for u4.0, but holds 16"):
        check_codes([3, 16], fmt, "x")
    with pytest.raises(ValueError, match="but holds -1"):
        check_codes([-1], fmt, "x")
    with pytest.raises(ValueError, match="but holds 18446744073709551615"):
        check_codes(np.array([2 ** 64 - 1], dtype=np.uint64), fmt, "x")


def test_requantize_against_floor():
    codes = np.arange(-300, 300, dtype=np.int64)
    for shift in range(1, 6):
        truncated = requantize(codes, 8, 8 - shift, Rounding.TRUNCATE)
        assert np.array_equal(truncated, np.floor(codes / 2 ** shift))
        nearest = requantize(codes, 8, 8 - shift, Rounding.NEAREST)
        assert np.array_equal(nearest, np.floor(codes / 2 ** shift + 0.5))
    assert np.array_equal(requantize(codes, 4, 6, Rounding.NEAREST), codes * 4)


def test_fxp_round_trip():
    fmt = FixedFormat(True, 18, 16)
    codes = np.array([-(1 << 17), -1, 0, 65536, (1 << 17) - 1])
    fxp = fmt.to_fxp(codes)
    assert isinstance(fxp, Fxp)
    assert np.array_equal(fxp.get_val(), fmt.to_float(codes))
    back_fmt, back = FixedFormat.from_fxp(fxp)
    assert back_fmt == fmt and np.array_equal(back, codes)


def test_dict_round_trip():
    fmt = FixedFormat(False, 23, 22)
    assert FixedFormat.from_dict(fmt.to_dict()) == fmt
    with pytest.raises(ValueError, match="exactly the keys"):
        FixedFormat.from_dict({"signed": False, "word_bits": 3})
