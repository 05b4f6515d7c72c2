"""The stall of a stream pipeline: a registered clock enable with the one-entry skid buffer at
its output that this needs (:func:`registered_enable`, :func:`skid_output`), or no clock enable
at all, with a FIFO at the output and credits at the input (:func:`credit_output`).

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

from amaranth.hdl import Mux, Signal, unsigned
from amaranth.lib import memory

__all__ = ["registered_enable", "skid_output", "credit_capacity", "CREDIT_LATENCY",
           "credit_output"]

#: Clock edges that :func:`credit_output` adds to a free-running pipeline's latency: its output
#: register.
CREDIT_LATENCY = 1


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


def credit_capacity(latency):
    """Entries of the output FIFO of a free-running pipeline of ``latency`` columns: the
    smallest power of two that holds every sample in flight with the output always ready
    (``latency + CREDIT_LATENCY`` of them) with one to spare, so that the credits never
    throttle the input then."""
    return 1 << (latency + CREDIT_LATENCY + 1).bit_length()


def credit_output(m, *, valid, payload, capacity, accepted, room, out_valid, out_ready,
                  out_payload, memory_attrs=None, name="credit"):
    """The output of a free-running pipeline: a FIFO that takes every valid sample of its last
    column, and the credits that keep it from overflowing.

    The pipeline has no clock enable: a sample in it moves on every clock, whether or not the
    output takes anything. So the input may take a sample only if there will be room for it
    at the end: ``room`` is high while fewer than ``capacity`` samples have been accepted and
    not yet delivered (those in the pipeline and those in the FIFO), and the FIFO holds
    ``capacity``. ``room`` comes from a counter, a register: the output's ``ready`` reaches
    no clock enable and no ``ready`` of the input in the same cycle.

    The output is a register, the FIFO's head: a sample enters it straight from the last
    column when nothing waits before it (:data:`CREDIT_LATENCY`, one edge), else it waits in
    the storage, whose asynchronous read (LUT RAM, or flip-flops where there is none) feeds
    the head; the head's multiplexer keeps synthesis from turning the read into a block RAM's,
    whose output is slow (5.6 ns on ECP5). The stream's rules hold: the head holds its valid
    bit and payload until taken. Synthesis may still fold the read address's register into
    the read and take a block RAM: ``memory_attrs`` says where it must not.

    Parameters
    ----------
    m : Module
    valid, payload : Value
        The last column's valid bit and payload, registers that update on every clock.
    capacity : int
        Entries, a power of two (:func:`credit_capacity`).
    accepted : Value
        High on a clock where the input takes a sample (at most one per clock; the caller
        takes one only while ``room`` is high).
    room : Signal
        Driven: whether the input may take a sample.
    out_valid, out_ready, out_payload : Signal
        The output stream.
    memory_attrs : dict, optional
        Attributes of the storage (:func:`fxshade.model.targets.memory_attributes`).
    name : str
        Prefix of the signal names.
    """
    assert capacity >= 2 and capacity & (capacity - 1) == 0, capacity
    width = len(payload)
    storage = memory.Memory(shape=unsigned(width), depth=capacity, init=[],
                            attrs=memory_attrs or {})
    m.submodules[f"{name}_fifo"] = storage
    write = storage.write_port()
    read = storage.read_port(domain="comb")
    bits = capacity.bit_length()  # one more than the address: full and empty differ
    produce = Signal(bits, name=f"{name}_produce")
    consume = Signal(bits, name=f"{name}_consume")
    head = Signal(width, name=f"{name}_head", reset_less=True)
    head_valid = Signal(name=f"{name}_head_valid")
    stored = produce != consume
    head_free = ~head_valid | out_ready
    # A sample goes straight into a free head when nothing is stored before it, else into the
    # storage, and the head takes the oldest stored one: in order either way.
    bypass = valid & ~stored & head_free
    take = stored & head_free
    m.d.comb += [write.addr.eq(produce[:-1]), write.data.eq(payload),
                 write.en.eq(valid & ~bypass), read.addr.eq(consume[:-1])]
    with m.If(valid & ~bypass):
        m.d.sync += produce.eq(produce + 1)
    with m.If(take):
        m.d.sync += [head.eq(read.data), head_valid.eq(1), consume.eq(consume + 1)]
    with m.Elif(bypass):
        m.d.sync += [head.eq(payload), head_valid.eq(1)]
    with m.Elif(out_ready):
        m.d.sync += head_valid.eq(0)
    delivered = head_valid & out_ready
    pending = Signal(range(capacity + 1), name=f"{name}_pending")
    m.d.sync += pending.eq(pending + accepted - delivered)
    m.d.comb += [room.eq(pending != capacity), out_valid.eq(head_valid),
                 out_payload.eq(head)]
