"""The bit-accurate model of the lobe datapath: the specification of the hardware.

:func:`evaluate` maps input codes to output codes exactly as the RTL does, stage by stage as
:class:`~fxshade.model.config.DatapathConfig` documents. It works on ``int64`` arrays in
chunks that stay in cache, updating one buffer in place; a configuration whose intermediates
would not fit ``int64`` runs the same steps on exact Python integers (``dtype=object``).
"""

import os
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from .config import DatapathConfig, INT64_BITS
from .fixed import Rounding, check_codes, check_range, requantize

__all__ = ["evaluate", "CHUNK", "default_threads", "broadcast_inputs", "flat_view"]


#: Elements per chunk: a few buffers of this many ``int64`` stay in the L2 cache.
CHUNK = 1 << 16


def broadcast_inputs(cos_code, n_code, config, whole=True):
    """``(cos, n, shape)``: the codes checked against their formats (``n`` from ``n_const``
    when it is None) and their broadcast shape; shared by the model's evaluators."""
    cos = check_codes(cos_code, config.cos, "cos_code", whole=whole)
    if n_code is None:
        if config.n_const is None:
            raise ValueError("n_code is required unless the configuration fixes n_const")
        n = np.int64(config.n_const)
    else:
        n = check_codes(n_code, config.n, "n_code", whole=whole or n_code_is_small(n_code))
        if config.n_const is not None and n.size and (n != config.n_const).any():
            raise ValueError(f"n_code must equal n_const = {config.n_const} for this "
                             f"configuration, or be omitted")
    try:
        shape = np.broadcast_shapes(cos.shape, n.shape)
    except ValueError:
        raise ValueError(f"cos_code of shape {cos.shape} and n_code of shape {n.shape} "
                         f"do not broadcast together") from None
    return cos, n, shape


def n_code_is_small(codes):
    return np.ndim(codes) == 0 or np.size(codes) == 1


def flat_view(array, shape):
    """``array`` broadcast to ``shape``, flattened; a single value becomes a stride-0 view."""
    if array.shape == shape:
        return np.ascontiguousarray(array).reshape(-1)
    if array.size == 1:
        return np.broadcast_to(array.reshape(1), (int(np.prod(shape)),))
    return np.broadcast_to(array, shape).reshape(-1)


class _Constants:
    """The datapath's constants, in the form that is fastest for the chunk's dtype.

    On the ``int64`` route the work is done in ``uint64`` (every value is non-negative after
    the input clamp, and the configuration guarantees that none reaches 2**63), where NumPy's
    shifts are fastest; bounds for ``minimum``/``maximum`` are whole arrays, since NumPy
    vectorizes those only between arrays.
    """

    def __init__(self, config, size, dtype):
        def bound(value, array_dtype=np.uint64):
            return np.full(size, value, dtype=array_dtype) if dtype is not object else value
        self.dtype = dtype
        self.zero = bound(0, np.int64)
        self.one_c = bound(config.cos.one)
        self.one_t = bound(config.t_full_format.one)
        self.a_code = config.a_code
        self.recip_code = config.normalization.recip_code
        self.split = _recip_split(config) if dtype is not object else None
        if dtype is not object:
            self.one_c_scalar = np.uint64(config.cos.one)
            self.one_t_scalar = np.uint64(config.t_full_format.one)
        else:
            self.one_c_scalar = config.cos.one
            self.one_t_scalar = config.t_full_format.one


def _recip_split(config):
    """How to compute ``s_k (n + A) (1/B)`` and its rounding in ``uint64`` when the product
    itself needs more than 63 bits: as ``p r_hi 2**L + p r_lo`` with ``p = s_k (n + A)``.

    Returns the limb width ``L``, or None if every intermediate fits ``uint64`` directly or
    no split keeps both partial products (and the rounding increment) below 2**63.
    """
    formats = config.intermediate_formats()
    if not config.normalization.enabled or config.fits_int64:
        return None
    if max(fmt.word_bits for name, fmt in formats.items() if name != "y_full") + 1 > INT64_BITS:
        return None
    p_bits = formats["factor_product"].word_bits
    r_bits = formats["recip"].word_bits
    shift = formats["y_full"].frac_bits - config.out.fmt.frac_bits
    room = INT64_BITS - 1 - p_bits
    low = max(0, r_bits - room)
    if low > min(room, shift) or shift > INT64_BITS - 1:
        return None
    return min(room, shift)


def _run_chunk(x, n, config, k, work, cos_range):
    """Run the datapath in place on ``x``, the cos codes of one chunk, signed.

    ``n`` is an unsigned array of the same length or a scalar; ``work`` is a scratch buffer;
    ``cos_range`` the smallest and largest code of ``x`` (the clamp is skipped where it would
    change nothing).
    """
    size = len(x)
    # c = clamp(cos, 0, 1), then d = 1 - c, exact.
    if cos_range[0] < 0:
        np.maximum(x, k.zero[:size] if k.dtype is not object else 0, out=x)
    if k.dtype is not object:
        x = x.view(np.uint64)
    if cos_range[1] > config.cos.one:
        np.minimum(x, k.one_c[:size] if k.dtype is not object else k.one_c, out=x)
    np.subtract(k.one_c_scalar, x, out=x)
    # m = d * n, exact.
    np.multiply(x, n, out=x)
    # t = max(0, 1 - m/g). With m's fraction bits plus k, m/g is m itself: clamp m to 1.0,
    # and 1 - m is one subtraction that never goes negative.
    np.minimum(x, k.one_t[:size] if k.dtype is not object else k.one_t, out=x)
    np.subtract(k.one_t_scalar, x, out=x)
    requantize(x, config.t_full_format.frac_bits, config.t.fmt.frac_bits, config.t.rounding,
               out=x)
    # k squarings, each re-quantized.
    frac = config.t.fmt.frac_bits
    for stage in config.squares:
        np.multiply(x, x, out=x)
        requantize(x, 2 * frac, stage.fmt.frac_bits, stage.rounding, out=x)
        frac = stage.fmt.frac_bits
    # Optional normalization y (n + A) (1/B), exact until the output rounding.
    norm = config.normalization
    if norm.enabled:
        if np.ndim(n):
            factor = np.add(n, type(n[0])(k.a_code), out=work[:size])
        else:
            factor = type(n)(int(n) + k.a_code)
        np.multiply(x, factor, out=x)
        frac += config.n.frac_bits + norm.recip_frac_bits
        if k.split is None:
            np.multiply(x, type(x[0])(k.recip_code), out=x)
        else:
            # floor((p r + h) / 2**s) = floor((p r_hi + floor((p r_lo + h) / 2**L)) / 2**(s-L))
            shift = frac - config.out.fmt.frac_bits
            low = np.multiply(x, np.uint64(k.recip_code & ((1 << k.split) - 1)),
                              out=work[:size])
            if config.out.rounding is Rounding.NEAREST and shift > 0:
                np.add(low, np.uint64(1 << (shift - 1)), out=low)
            np.right_shift(low, np.uint64(k.split), out=low)
            np.multiply(x, np.uint64(k.recip_code >> k.split), out=x)
            np.add(x, low, out=x)
            np.right_shift(x, np.uint64(shift - k.split), out=x)
            return x
    requantize(x, frac, config.out.fmt.frac_bits, config.out.rounding, out=x)
    return x


def default_threads():
    """Threads :func:`evaluate` uses by default: the environment variable ``FXSHADE_THREADS``
    if set (worker processes of a parallel sweep set it to 1), else the cores this process
    may run on."""
    value = os.environ.get("FXSHADE_THREADS")
    if value is not None:
        if not value.isdigit() or int(value) < 1:
            raise ValueError(f"FXSHADE_THREADS must be an integer >= 1, not {value!r}")
        return int(value)
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def evaluate(cos_code, n_code=None, config=None, *, threads=None):
    """Evaluate the lobe datapath bit-accurately.

    Parameters
    ----------
    cos_code : array_like of int
        Codes of ``config.cos``; every code of the format is accepted (codes below 0 clamp to
        0, codes above 1.0 to 1.0).
    n_code : array_like of int, optional
        Codes of ``config.n``; broadcast against ``cos_code``. May be omitted when the
        configuration fixes ``n_const``.
    config : DatapathConfig, optional
        Defaults to ``DatapathConfig()``.
    threads : int, optional
        Worker threads (NumPy releases the GIL in its loops); defaults to
        :func:`default_threads`. Inputs shorter than two chunks per thread use fewer. The
        result does not depend on it.

    Returns
    -------
    ndarray of int64
        Codes of ``config.out.fmt``, of the broadcast shape of the inputs.

    Raises
    ------
    TypeError
        If an input is not of an integer dtype.
    ValueError
        If a code is outside its format, the shapes do not broadcast, or ``n_code`` differs
        from the configuration's ``n_const``.
    """
    if config is None:
        config = DatapathConfig()
    elif not isinstance(config, DatapathConfig):
        raise TypeError(f"config must be a DatapathConfig, not {type(config).__name__}")
    cos, n, shape = broadcast_inputs(cos_code, n_code, config, whole=False)
    size = int(np.prod(shape))
    result = np.empty(size, dtype=np.int64)
    if size == 0:
        return result.reshape(shape)
    cos_flat = flat_view(cos, shape)
    n_scalar = n.size == 1
    n_flat = n.reshape(-1) if n_scalar else flat_view(n, shape)
    fast = config.fits_int64 or _recip_split(config) is not None
    if threads is None:
        threads = default_threads()
    elif isinstance(threads, bool) or not isinstance(threads, int) or threads < 1:
        raise ValueError(f"threads must be an int >= 1, not {threads!r}")
    threads = max(1, min(threads, size // (2 * CHUNK)))
    if not fast:
        threads = 1  # Python integers hold the GIL: threads would only add overhead.

    def run_range(begin, end):
        chunk = min(CHUNK, end - begin)
        dtype = np.int64 if fast else object
        constants = _Constants(config, chunk, dtype)
        buf = None if fast else np.empty(chunk, dtype=object)
        work = np.empty(chunk, dtype=np.uint64 if fast else object)
        for start in range(begin, end, chunk):
            stop = min(start + chunk, end)
            # Inputs are range-checked a chunk at a time, while the chunk is in cache; on an
            # error nothing is returned, so no partial result escapes.
            cos_range = check_range(cos_flat[start:stop], config.cos, "cos_code")
            if not n_scalar:
                check_range(n_flat[start:stop], config.n, "n_code")
            if fast:
                # The chunk is computed in place in its slice of the result. n codes are
                # non-negative (checked): reinterpreting them as uint64 is exact.
                x = result[start:stop]
                np.copyto(x, cos_flat[start:stop])
                nn = (n_flat[0].view(np.uint64) if n_scalar
                      else n_flat[start:stop].view(np.uint64))
                _run_chunk(x, nn, config, constants, work, cos_range)
            else:
                x = buf[:stop - start]
                x[...] = cos_flat[start:stop].tolist()
                nn = (int(n_flat[0]) if n_scalar
                      else np.array(n_flat[start:stop].tolist(), dtype=object))
                result[start:stop] = _run_chunk(x, nn, config, constants, work, cos_range)

    if threads == 1:
        run_range(0, size)
    else:
        per_thread = -(-size // threads // CHUNK) * CHUNK
        bounds = [(begin, min(begin + per_thread, size)) for begin in range(0, size, per_thread)]
        with ThreadPoolExecutor(max_workers=threads) as pool:
            for future in [pool.submit(run_range, begin, end) for begin, end in bounds]:
                future.result()
    return result.reshape(shape)
