"""A stream pipeline built column by column: the structure every unit's datapath shares.

A :class:`Pipe` is a chain of register columns that all update under one clock enable, each
column holding the live values of the datapath and a valid bit. A datapath is written as plain
Amaranth expressions between calls of :meth:`Pipe.register`; values that a later stage needs
but this one does not touch are carried (:meth:`Pipe.carry_in`, :meth:`Pipe.carry_out`), so
that a stage can be written once and used alone (a unit of its own) or inside a larger unit
(the lighting unit carries the material past the lobe). A carried value is delayed by a
register chain, or where the target has LUT RAM and the delay is long, by a delay line in it.
:func:`build_stream` wraps a datapath in the stream handshake, with the global stall either
combinational or a register, or with no stall and an output FIFO (:mod:`fxshade.hdl.stall`).
"""

from amaranth.hdl import C, Cat, Signal, unsigned
from amaranth.lib import memory

from .stall import (BANK_DEPTH, credit_capacity, credit_output, registered_enable,
                    skid_output)

__all__ = ["Pipe", "build_stream", "DELAY_REGISTERS"]


#: Carried values are delayed by registers up to this many columns; longer delays, where the
#: pipe has delay lines, are LUT RAM.
DELAY_REGISTERS = 3


class Pipe:
    """The register columns of a pipeline under one clock enable.

    Parameters
    ----------
    m : Module
    enable : Value
        The clock enable of every column.
    valid : Value
        The valid bit of the samples entering the first column.
    delay_attrs : dict, optional
        Build the delays of carried values longer than :data:`DELAY_REGISTERS` columns as
        delay lines in memories with these attributes
        (:func:`fxshade.model.targets.memory_attributes` of ``"delay"``); without (or with
        none), and for the shorter delays, they are register chains.

    Attributes
    ----------
    valid : Value
        The valid bit of the last column so far.
    columns : int
        Register columns so far: the latency of the datapath built.
    """

    def __init__(self, m, enable, valid, *, delay_attrs=None):
        self.m = m
        self.enable = enable
        self.valid = valid
        self.columns = 0
        self._names = []
        self._carried = {}
        self._updates = []
        self._delay_attrs = delay_attrs
        self._lines = [0]

    def register(self, values, name):
        """One register column: ``values`` (``{key: Value}``) registered, the valid bit with
        them; returns the registered ``values``. Register names are ``{name}_{key}``. The
        carried values (:meth:`carry_in`) are registered too, as if they were in ``values``."""
        clash = set(values) & set(self._carried)
        assert not clash, f"carried values shadowed in column {name}: {sorted(clash)}"
        registered = {}
        for key, value in values.items():
            registered[key] = self._reg(value, f"{name}_{key}")
        valid = Signal(name=f"{name}_valid")
        self._updates.append(valid.eq(self.valid))
        self.valid = valid
        self.columns += 1
        self._names.append(name)
        return registered

    @property
    def carried(self):
        """The keys of the values carried (:meth:`carry_in`) and not yet taken."""
        return tuple(self._carried)

    def carry_in(self, values):
        """Carry ``values`` (``{key: Value}``) along the columns to come, for a later stage:
        :meth:`carry_out` takes them back, delayed by the columns built in between."""
        clash = set(values) & set(self._carried)
        assert not clash, f"carried twice: {sorted(clash)}"
        self._carried.update({key: (value, self.columns) for key, value in values.items()})

    def carry_out(self, *keys):
        """Take back the carried values ``keys`` (all of them when none is named), as of the
        current column: ``{key: Value}``. The values that entered on the same column share one
        delay line."""
        keys = keys or tuple(self._carried)
        taken = {key: self._carried.pop(key) for key in keys}
        groups = {}
        for key, (value, column) in taken.items():
            groups.setdefault(column, {})[key] = value
        out = {}
        for column, values in groups.items():
            out.update(self._delay(values, column))
        return {key: out[key] for key in keys}

    def _delay(self, values, column):
        delay = self.columns - column
        names = self._names[column:]
        if not self._delay_attrs or delay <= DELAY_REGISTERS:
            for name in names:
                values = {key: self._reg(value, f"{name}_{key}") for key, value in values.items()}
            return values
        # A delay line: one word of every value, through segments of LUT RAM (a register for a
        # last single column).
        word = Cat(*values.values())
        left = delay
        while left:
            if left == 1:
                word = self._reg(word, f"delay{self._lines[0]}_tail")
                self._lines[0] += 1
                break
            segment = min(left, BANK_DEPTH)
            word = self._delay_segment(word, segment)
            left -= segment
        out, offset = {}, 0
        for key, value in values.items():
            width = len(value)
            part = word[offset:offset + width]
            out[key] = part.as_signed() if value.shape().signed else part
            offset += width
        return out

    def _delay_segment(self, word, delay):
        # The word goes into entry `write` on every enabled edge, and entry `write - (delay -
        # 1)` is read into the output register: `delay` clocks in all, 2 to BANK_DEPTH (the
        # read never at the entry being written). Each segment's pointers start at their own
        # value, so that synthesis keeps them apart and no pointer fans out to every RAM.
        index = self._lines[0]
        self._lines[0] += 1
        storage = memory.Memory(shape=unsigned(len(word)), depth=BANK_DEPTH, init=[],
                                attrs=self._delay_attrs)
        self.m.submodules[f"delay{index}"] = storage
        write_port = storage.write_port()
        read_port = storage.read_port(domain="comb")
        bits = BANK_DEPTH.bit_length() - 1
        write = Signal(bits, name=f"delay{index}_write", init=index % BANK_DEPTH)
        read = Signal(bits, name=f"delay{index}_read",
                      init=(index - (delay - 1)) % BANK_DEPTH)
        self.m.d.comb += [write_port.addr.eq(write), write_port.data.eq(word),
                          write_port.en.eq(self.enable), read_port.addr.eq(read)]
        self._updates += [write.eq(write + 1), read.eq(read + 1)]
        return self._reg(read_port.data, f"delay{index}_out")

    def fork(self):
        """A pipe that builds columns beside this one: the same enable, valid bit and update
        list, nothing carried. Join it again with :meth:`join` once both have the same number
        of columns."""
        fork = Pipe(self.m, self.enable, self.valid, delay_attrs=self._delay_attrs)
        fork.columns = self.columns
        fork._names = list(self._names)
        fork._updates = self._updates
        fork._lines = self._lines
        return fork

    def join(self, forks):
        """Take back ``forks`` (of :meth:`fork`), built to the same column as this pipe: their
        carried values are carried by this one; their valid bits equal this one's."""
        for fork in forks:
            assert fork.columns == self.columns, (fork.columns, self.columns)
            clash = set(fork._carried) & set(self._carried)
            assert not clash, f"carried values in two lanes: {sorted(clash)}"
            self._carried.update(fork._carried)

    def _reg(self, value, name):
        reg = Signal(value.shape(), name=name, reset_less=True)
        self._updates.append(reg.eq(value))
        return reg

    def close(self):
        """Add the columns' updates to the module, under the enable. Call once, at the end,
        when nothing is carried."""
        assert not self._carried, f"carried and never taken: {sorted(self._carried)}"
        with self.m.If(self.enable):
            self.m.d.sync += self._updates
        self._updates = []


def build_stream(m, datapath, *, registered_stall, in_valid, in_ready, out_valid, out_ready,
                 out_payload, free_running=False, accepted=None, memory_attrs=None,
                 delay_attrs=None):
    """Build ``datapath`` as a stream pipeline that stalls as a whole, or that never stalls.

    Parameters
    ----------
    m : Module
    datapath : callable
        ``datapath(pipe) -> Value``: builds the columns on ``pipe`` (a :class:`Pipe` whose
        enable and input valid bit are set) and returns the payload of its last column, a
        register (the output stage must end with :meth:`Pipe.register`).
    registered_stall : bool
        The enable from a flip-flop, with a skid buffer at the output
        (:func:`~fxshade.hdl.stall.skid_output`); else ``~(out_valid & ~out_ready)``.
    in_valid, in_ready, out_valid, out_ready, out_payload : Value
        The streams' signals.
    free_running : bool
        No enable (the pipe's is the constant 1): the outputs go into a FIFO and ``in_ready``
        is its credit (:func:`~fxshade.hdl.stall.credit_output`); the latency is
        :data:`~fxshade.hdl.stall.CREDIT_LATENCY` more than the columns.
    accepted : Value, optional
        With ``free_running``, for a caller that feeds the pipe itself (several pipe samples
        per stream sample): the stream's acceptances, which the credits count; ``in_valid``
        is then the pipe's own input valid bit and ``in_ready`` the credit, which the caller
        must hold its acceptances to. By default a stream sample is a pipe sample.
    memory_attrs : dict, optional
        With ``free_running``, the attributes of the FIFO's storage
        (:func:`fxshade.model.targets.memory_attributes`).
    delay_attrs : dict, optional
        The attributes of the pipe's delay lines (:class:`Pipe`); without, no delay lines.

    Returns
    -------
    Pipe
        The pipe, closed; its ``columns`` is the latency of the columns.
    """
    if free_running:
        assert not registered_stall
        room = Signal(name="credit_room")
        if accepted is None:
            m.d.comb += in_ready.eq(room)
            accepted = in_valid & room
            pipe = Pipe(m, C(1, 1), accepted, delay_attrs=delay_attrs)
        else:
            m.d.comb += in_ready.eq(room)
            pipe = Pipe(m, C(1, 1), in_valid, delay_attrs=delay_attrs)
        payload = datapath(pipe)
        pipe.close()
        credit_output(m, valid=pipe.valid, payload=payload,
                      capacity=credit_capacity(pipe.columns), accepted=accepted, room=room,
                      out_valid=out_valid, out_ready=out_ready, out_payload=out_payload,
                      memory_attrs=memory_attrs)
        return pipe
    if registered_stall:
        enable = registered_enable()
    else:
        stall = Signal()
        m.d.comb += [stall.eq(out_valid & ~out_ready), in_ready.eq(~stall)]
        enable = ~stall
    pipe = Pipe(m, enable, in_valid, delay_attrs=delay_attrs)
    payload = datapath(pipe)
    pipe.close()
    if registered_stall:
        skid_output(m, enable, valid=pipe.valid, payload=payload, in_ready=in_ready,
                    out_valid=out_valid, out_ready=out_ready, out_payload=out_payload)
    else:
        m.d.comb += [out_valid.eq(pipe.valid), out_payload.eq(payload)]
    return pipe
