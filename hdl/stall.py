"""A registered stall: the clock enable of a stream pipeline from a flip-flop, and the one-entry
skid buffer at its output that this needs.

A global-stall pipeline updates every register column under ``~(valid & ~ready)`` computed from
the output stream in the same cycle; at a high clock rate that combinational enable, fanned out
to every register, is the critical path. Here the enable ``en`` is a register, and so is the
input's ``ready`` (``en`` itself). The price is one clock of reaction: on the edge where the
output is refused, the pipeline still moves, and the sample that was on the output goes into
the buffer. The buffer is full exactly while ``en`` is low, and while it is full the pipeline
holds, so one entry always suffices::

    en = 1 (buffer empty): the output is the last column; the pipeline moves.
        If the output is valid and refused, the buffer takes it and en becomes 0.
    en = 0 (buffer full): the output is the buffer; the pipeline holds.
        When the output is taken, en becomes 1, and the last column (held) is next.

So ``en' = ready | (en & ~valid)``: the output's ``ready`` reaches the D input of ``en`` and
nothing else. The buffer's data register loads the last column whenever ``en`` is high (its
clock enable is ``en`` too); its valid bit is ``~en``. An output taken the first time it is
presented comes straight from the last column: the latency is unchanged. With ``ready`` held
high the buffer is never used and the pipeline takes and gives one sample per clock; under
backpressure every sample leaves once, in order, and a refused output holds its valid bit and
its payload (the last column's sample is copied into the buffer on the refused edge).
"""

from amaranth.hdl import Mux, Signal

__all__ = ["registered_enable", "skid_output"]


def registered_enable(name="pipe_en"):
    """The clock enable of a registered-stall pipeline: a register, high after reset (the skid
    buffer empty). :func:`skid_output` drives it."""
    return Signal(name=name, init=1)


def skid_output(m, en, *, valid, payload, in_ready, out_valid, out_ready, out_payload,
                name="skid"):
    """Drive ``en`` (:func:`registered_enable`), ``in_ready`` and the output stream from the
    pipeline's last column through a one-entry skid buffer.

    Parameters
    ----------
    m : Module
    en : Signal
        The pipeline's clock enable, a register: every column of the pipeline (including the
        last, ``valid`` and ``payload``) updates on an edge where it is high, and only then.
    valid, payload : Value
        The last column's valid bit and payload, registers that update under ``en``.
    in_ready, out_valid, out_ready, out_payload : Signal
        The input stream's ``ready`` (driven: ``en``) and the output stream.
    name : str
        Prefix of the buffer's signal names.
    """
    skid = Signal(payload.shape(), name=f"{name}_payload", reset_less=True)
    with m.If(en):
        # Loaded whenever the pipeline moves; it counts only when that edge refused the output.
        m.d.sync += skid.eq(payload)
    m.d.sync += en.eq(out_ready | (en & ~valid))
    m.d.comb += [
        in_ready.eq(en),
        out_valid.eq(valid | ~en),
        out_payload.eq(Mux(en, payload, skid)),
    ]
