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

from .fixed import select

__all__ = ["registered_enable", "skid_output", "stall_latency", "credit_capacity",
           "CREDIT_LATENCY", "BANK_DEPTH", "QUEUE_ENTRIES",
           "credit_output"]

#: Clock edges that :func:`credit_output` adds to a free-running pipeline's latency: the write
#: into its storage, the read of its banks, the choice of a bank and its output register.
CREDIT_LATENCY = 4

#: Entries of the queue before the head of :func:`credit_output`, a power of two: a read
#: reserves one from its issue until the head loads it, two clocks at least.
QUEUE_ENTRIES = 4

#: Entries of a bank of the FIFO's storage: ECP5's LUT RAM (DPR16X4), so that a bank's read is
#: one LUT RAM and no multiplexer.
BANK_DEPTH = 16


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
    # Whether the buffer holds a sample: ~en, in a register of its own, so that the output
    # stream's logic is not shared with the enable's next value (which ABC would otherwise
    # compute from out_valid, one LUT deeper).
    full = Signal(name=f"{name}_full")
    moves = out_ready | (en & ~valid)
    m.d.sync += [en.eq(moves), full.eq(~moves)]
    m.d.comb += [
        in_ready.eq(en),
        out_valid.eq(valid | full),
        out_payload.eq(Mux(full, skid, payload)),
    ]


def stall_latency(pipeline):
    """Clock edges that the stall of ``pipeline`` adds to its columns:
    :data:`CREDIT_LATENCY` when it is free-running, else none (the skid buffer of a registered
    stall adds none)."""
    return CREDIT_LATENCY if pipeline.free_running else 0


def credit_capacity(latency):
    """Entries of the output FIFO of a free-running pipeline of ``latency`` columns: the
    smallest power of two that holds every sample in flight with the output always ready
    (``latency + CREDIT_LATENCY`` of them) with two to spare, so that the credits, counted a
    clock late (:func:`credit_output`), never throttle the input then."""
    return 1 << (latency + CREDIT_LATENCY + 1).bit_length()


def credit_output(m, *, valid, payload, capacity, accepted, room, out_valid, out_ready,
                  out_payload, memory_attrs=None, name="credit"):
    """The output of a free-running pipeline: a FIFO that takes every valid sample of its last
    column, and the credits that keep it from overflowing.

    The pipeline has no clock enable: a sample in it moves on every clock, whether or not the
    output takes anything. So the input may take a sample only if there will be room for it
    at the end: ``room`` is high while at most ``capacity - 2`` samples had been accepted and
    not yet delivered (those in the pipeline and those in the FIFO) a clock before, so that
    with the one the clock in between may have accepted, the FIFO, of ``capacity`` entries,
    never overflows. ``room`` comes from a counter, a register, which counts the registered
    acceptances and deliveries: the output's ``ready`` and the input's ``valid`` reach no
    clock enable, no ``ready`` of the input and no carry chain in the same cycle.

    The output is a register, the head of a queue of :data:`QUEUE_ENTRIES` registers: a sample
    is written into the storage (banks of :data:`BANK_DEPTH` entries) on one edge, every bank
    is read into a register of its own on the next, the bank holding it is chosen into an
    entry of the queue on the one after, and the head takes it on the next,
    :data:`CREDIT_LATENCY` edges in all: no path reads a bank and chooses between banks, and
    the output's ``ready`` reaches only the head's enable and valid bit. Synthesis may fold the
    read address's register into the read and take a block RAM, whose output is slow (5.8 ns
    on ECP5): ``memory_attrs`` says where it must not. The stream's rules hold: the head holds
    its valid bit and payload until taken.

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
    depth = min(capacity, BANK_DEPTH)
    banks = capacity // depth
    low = depth.bit_length() - 1  # address bits within a bank
    bits = capacity.bit_length() - 1  # the address
    produce = Signal(bits, name=f"{name}_produce")
    consume = Signal(bits, name=f"{name}_consume")
    # The read in two steps, so that no path has a bank's read and the choice between banks:
    # every bank is read at the low bits of consume into a register of its own (stage 1),
    # then the bank that consume's high bits named goes into an entry of the output queue.
    issue = Signal(name=f"{name}_issue")
    read_valid = Signal(name=f"{name}_read_valid")
    read_bank = Signal(range(banks), name=f"{name}_read_bank")
    read_data = []
    for bank in range(banks):
        storage = memory.Memory(shape=unsigned(width), depth=depth, init=[],
                                attrs=memory_attrs or {})
        m.submodules[f"{name}_fifo{bank}"] = storage
        write = storage.write_port()
        read = storage.read_port(domain="comb")
        selected = produce[low:] == bank if banks > 1 else 1
        m.d.comb += [write.addr.eq(produce[:low]), write.data.eq(payload),
                     write.en.eq(valid & selected), read.addr.eq(consume[:low])]
        data = Signal(width, name=f"{name}_read{bank}", reset_less=True)
        m.d.sync += data.eq(read.data)
        read_data.append(data)
    with m.If(valid):
        m.d.sync += produce.eq(produce + 1)
    with m.If(issue):
        m.d.sync += consume.eq(consume + 1)
    m.d.sync += read_valid.eq(issue)
    if banks > 1:
        m.d.sync += read_bank.eq(consume[low:])
    # The queue: the chosen bank is written into one of QUEUE_ENTRIES registers, and the head
    # (the output) loads the oldest of them whenever it is empty or taken. A read reserves an
    # entry when it is issued, until the head loads it; three counters, modulo twice the
    # entries (a wrap bit above the index), say which entries are issued, written and loaded
    # (the reads issued are the read pointer's low bits), and ``ready`` reaches only the
    # head's enable.
    slot_bits = QUEUE_ENTRIES.bit_length()
    assert bits >= slot_bits, (capacity, QUEUE_ENTRIES)
    issued = consume[:slot_bits]
    written = Signal(slot_bits, name=f"{name}_written")
    loaded = Signal(slot_bits, name=f"{name}_loaded")
    entries = [Signal(width, name=f"{name}_queue{index}", reset_less=True)
               for index in range(QUEUE_ENTRIES)]
    arriving = select(read_data, read_bank)
    with m.If(read_valid):
        for index, entry in enumerate(entries):
            with m.If(written[:-1] == index):
                m.d.sync += entry.eq(arriving)
        m.d.sync += written.eq(written + 1)
    # Issue is one LUT of two registers. Whether a sample is stored and not yet read is a
    # register, kept from the cases of the next clock's count: one more stored and none read,
    # one read and none stored (then some are left if exactly one was not), or neither or
    # both. consume + 1 is a register of its own, so that the issue reaches no carry chain.
    # Crowded: at least all entries but one were reserved a clock before; with at most one
    # issue since, one more still fits.
    consume_next = Signal(bits, name=f"{name}_consume_next", init=1)
    with m.If(issue):
        m.d.sync += consume_next.eq(consume_next + 1)
    any_unread = Signal(name=f"{name}_any_unread")
    m.d.sync += any_unread.eq(Mux(valid & ~issue, 1,
                                  Mux(~valid & issue, produce != consume_next, any_unread)))
    crowded = Signal(name=f"{name}_crowded")
    m.d.sync += crowded.eq((issued - loaded)[:slot_bits] >= QUEUE_ENTRIES - 1)
    m.d.comb += issue.eq(any_unread & ~crowded)
    head = Signal(width, name=f"{name}_head", reset_less=True)
    head_valid = Signal(name=f"{name}_head_valid")
    taken = head_valid & out_ready
    # Whether an entry is written and not yet loaded, a register kept as any_unread is, so
    # that the output's ready is one LUT from the head's enable.
    loaded_next = Signal(slot_bits, name=f"{name}_loaded_next", init=1)
    waiting = Signal(name=f"{name}_waiting")
    load = waiting & (~head_valid | out_ready)
    m.d.sync += waiting.eq(Mux(read_valid & ~load, 1,
                               Mux(~read_valid & load, written != loaded_next, waiting)))
    with m.If(load):
        m.d.sync += [head.eq(select(entries, loaded[:-1])), loaded.eq(loaded + 1),
                     loaded_next.eq(loaded_next + 1)]
    m.d.sync += head_valid.eq(load | (head_valid & ~out_ready))

    # The counter takes the acceptances and deliveries of the clock before, registered, so
    # that neither the input's valid nor the output's ready reaches its carry chain. It
    # starts at one: it is one more than the samples in flight a clock ago, so that its top
    # bit is set as soon as one more acceptance, not yet counted, could fill the FIFO.
    accepted_late = Signal(name=f"{name}_accepted_late")
    delivered_late = Signal(name=f"{name}_delivered_late")
    m.d.sync += [accepted_late.eq(accepted), delivered_late.eq(taken)]
    pending = Signal(range(capacity + 2), name=f"{name}_pending", init=1)
    # One carry chain: the change is -1, 0 or +1 (all ones, zero or one in pending's width).
    change = Mux(accepted_late, Mux(delivered_late, 0, 1),
                 Mux(delivered_late, (1 << len(pending)) - 1, 0))
    m.d.sync += pending.eq((pending + change)[:len(pending)])
    m.d.comb += [room.eq(~pending[-1]), out_valid.eq(head_valid), out_payload.eq(head)]
