"""A stream pipeline built column by column: the structure every unit's datapath shares.

A :class:`Pipe` is a chain of register columns that all update under one clock enable, each
column holding the live values of the datapath and a valid bit. A datapath is written as plain
Amaranth expressions between calls of :meth:`Pipe.register`; values that a later stage needs
but this one does not touch ride along in :attr:`Pipe.carry`, so that a stage can be written
once and used alone (a unit of its own) or inside a larger unit (the lighting unit carries the
material past the lobe). :func:`build_stream` wraps a datapath in the stream handshake, with
the global stall either combinational or a register, or with no stall and an output FIFO
(:mod:`fxshade.hdl.stall`).
"""

from amaranth.hdl import C, Signal

from .stall import credit_capacity, credit_output, registered_enable, skid_output

__all__ = ["Pipe", "build_stream"]


class Pipe:
    """The register columns of a pipeline under one clock enable.

    Parameters
    ----------
    m : Module
    enable : Value
        The clock enable of every column.
    valid : Value
        The valid bit of the samples entering the first column.

    Attributes
    ----------
    valid : Value
        The valid bit of the last column so far.
    columns : int
        Register columns so far: the latency of the datapath built.
    carry : dict
        ``{key: value}`` registered in every column besides the values passed to
        :meth:`register`, and replaced by the registered copies.
    """

    def __init__(self, m, enable, valid):
        self.m = m
        self.enable = enable
        self.valid = valid
        self.columns = 0
        self.carry = {}
        self._updates = []

    def register(self, values, name):
        """One register column: ``values`` (``{key: Value}``) and :attr:`carry` registered, the
        valid bit with them; returns the registered ``values``. Register names are
        ``{name}_{key}``."""
        clash = set(values) & set(self.carry)
        assert not clash, f"carried values shadowed in column {name}: {sorted(clash)}"
        registered = {}
        for key, value in values.items():
            registered[key] = self._reg(value, f"{name}_{key}")
        self.carry = {key: self._reg(value, f"{name}_{key}")
                      for key, value in self.carry.items()}
        valid = Signal(name=f"{name}_valid")
        self._updates.append(valid.eq(self.valid))
        self.valid = valid
        self.columns += 1
        return registered

    def fork(self):
        """A pipe that builds columns beside this one: the same enable, valid bit and update
        list, an empty :attr:`carry`. Join it again with :meth:`join` once both have the same
        number of columns."""
        fork = Pipe(self.m, self.enable, self.valid)
        fork.columns = self.columns
        fork._updates = self._updates
        return fork

    def join(self, forks):
        """Take back ``forks`` (of :meth:`fork`), built to the same column as this pipe: their
        carried values join :attr:`carry`; their valid bits equal this one's."""
        for fork in forks:
            assert fork.columns == self.columns, (fork.columns, self.columns)
            clash = set(fork.carry) & set(self.carry)
            assert not clash, f"carried values in two lanes: {sorted(clash)}"
            self.carry.update(fork.carry)

    def _reg(self, value, name):
        reg = Signal(value.shape(), name=name, reset_less=True)
        self._updates.append(reg.eq(value))
        return reg

    def close(self):
        """Add the columns' updates to the module, under the enable. Call once, at the end."""
        with self.m.If(self.enable):
            self.m.d.sync += self._updates
        self._updates = []


def build_stream(m, datapath, *, registered_stall, in_valid, in_ready, out_valid, out_ready,
                 out_payload, free_running=False, accepted=None, memory_attrs=None):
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
            pipe = Pipe(m, C(1, 1), accepted)
        else:
            m.d.comb += in_ready.eq(room)
            pipe = Pipe(m, C(1, 1), in_valid)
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
    pipe = Pipe(m, enable, in_valid)
    payload = datapath(pipe)
    pipe.close()
    if registered_stall:
        skid_output(m, enable, valid=pipe.valid, payload=payload, in_ready=in_ready,
                    out_valid=out_valid, out_ready=out_ready, out_payload=out_payload)
    else:
        m.d.comb += [out_valid.eq(pipe.valid), out_payload.eq(payload)]
    return pipe
