"""The unit interface: what every flow of fxshade needs from a unit, and nothing more.

A *unit* is one hardware operator with its specification, in the spirit of FloPoCo's
Operator: its configuration; :meth:`Unit.evaluate`, the bit-accurate model that *is* the
specification; its Amaranth component; its latency; the formats of its ports; and its own test
inputs (corners, uniform and biased random vectors, the exhaustive space where it is small
enough). Export (:mod:`fxshade.hdl.export`), co-simulation, synthesis, comparison and the
reports take a unit, so that adding a unit adds no flow.

A unit's component is a :class:`amaranth.lib.wiring.Component` with two streams:

* ``input``: ``In(stream.Signature(StructLayout({field: shape, ...})))``, one field per input
  of :attr:`Unit.input_formats`, in that order;
* ``output``: ``Out(stream.Signature(shape))`` for a unit with one output (the only kind so
  far), codes of :attr:`Unit.output_formats`.

A sample moves on a rising edge where valid and ready are both high; once valid rises, valid
and payload hold until the transfer. The Verilog of a unit has the ports ``clk``, ``rst``,
``in_valid``, ``in_ready``, ``in_<field>`` for each input, ``out_valid``, ``out_ready`` and
``out_<field>`` for each output (:func:`port_roles`).
"""

import numpy as np

from fxshade.model.fixed import FixedFormat, check_codes

__all__ = ["Unit", "port_roles", "check_mapping_options"]


def check_mapping_options(multiplier, registered_stall):
    """Validate the options of a unit whose configuration has no pipeline of its own: the
    multiplier mapping (one of ``MULTIPLIER_BUILDS``) and the registered stall (a bool).

    Raises
    ------
    ValueError
        Naming the option and what it allows.
    """
    from fxshade.model.targets import MULTIPLIER_BUILDS
    if multiplier not in MULTIPLIER_BUILDS:
        raise ValueError(f"multiplier must be one of {', '.join(MULTIPLIER_BUILDS)}, "
                         f"not {multiplier!r}")
    if not isinstance(registered_stall, bool):
        raise ValueError(f"registered_stall must be a bool, not {registered_stall!r}")


def port_roles(unit):
    """``{role: (direction, shape_or_format)}`` of the Verilog ports of ``unit``, in order.

    ``direction`` is ``"input"`` or ``"output"``; the value is ``1`` for the clock, the reset
    and the handshake bits, else the field's :class:`~fxshade.model.fixed.FixedFormat`.
    """
    roles = {"clk": ("input", 1), "rst": ("input", 1), "in_valid": ("input", 1),
             "in_ready": ("output", 1)}
    roles.update({f"in_{field}": ("input", fmt) for field, fmt in unit.input_formats.items()})
    roles.update({"out_valid": ("output", 1), "out_ready": ("input", 1)})
    roles.update({f"out_{field}": ("output", fmt)
                  for field, fmt in unit.output_formats.items()})
    return roles


class Unit:
    """A hardware unit with its bit-accurate specification.

    Subclasses set :attr:`kind` and :attr:`config_type` and implement the members marked
    *abstract*. Units are values: two units of the same kind with equal configurations and
    options are equal, and :meth:`to_dict` / :func:`fxshade.hdl.units.unit_from_dict` round-trip.

    Attributes
    ----------
    kind : str
        The unit's kind, as the sidecar's ``"kind"`` names it.
    config_type : type
        The class of its configuration.
    """

    kind = None
    config_type = None

    def __init__(self, config=None):
        if config is None:
            config = self.config_type()
        elif not isinstance(config, self.config_type):
            raise TypeError(f"config must be a {self.config_type.__name__}, "
                            f"not {type(config).__name__}")
        self._config = config

    @property
    def config(self):
        return self._config

    def options(self):
        """Options of the unit that are not in its configuration, as a JSON-ready dict."""
        return {}

    def __eq__(self, other):
        return type(self) is type(other) and self.to_dict() == other.to_dict()

    def __hash__(self):
        return hash((self.kind, repr(self.to_dict())))

    def __repr__(self):
        return f"{type(self).__name__}({self._config!r}, **{self.options()!r})"

    def to_dict(self):
        """``{"kind", "config", "options"}``, JSON-ready."""
        return {"kind": self.kind, "config": self._config.to_dict(), "options": self.options()}

    # Abstract: the specification.

    @property
    def name(self):
        """The default name of the unit's Verilog module (abstract)."""
        raise NotImplementedError

    @property
    def description(self):
        """One line for people: what the unit computes and how (abstract)."""
        raise NotImplementedError

    @property
    def input_formats(self):
        """``{field: FixedFormat}`` of the inputs, in port order (abstract)."""
        raise NotImplementedError

    @property
    def output_formats(self):
        """``{field: FixedFormat}`` of the outputs, in port order (abstract)."""
        raise NotImplementedError

    @property
    def latency(self):
        """Clock edges from the acceptance of a sample to its presentation, without stalls
        (abstract)."""
        raise NotImplementedError

    @property
    def samples_per_clock(self):
        """Samples the unit accepts and delivers per clock without stalls (1: a fully
        pipelined unit)."""
        return 1

    @property
    def simulatable(self):
        """Whether the emitted Verilog simulates without vendor models (no DSP primitives)."""
        return True

    def _evaluate(self, inputs, threads=None):
        """``{field: codes}`` of the outputs for checked ``inputs``, on up to ``threads``
        threads where the model can use several (abstract)."""
        raise NotImplementedError

    def component(self, *, behavioural_dsp=False):
        """A new Amaranth component of the unit (abstract).

        With ``behavioural_dsp``, vendor DSP primitives are replaced by the same register
        structure in Amaranth arithmetic, for simulation.
        """
        raise NotImplementedError

    def corner_inputs(self):
        """``{field: codes}``: the unit's corner cases (abstract)."""
        raise NotImplementedError

    def uniform_inputs(self, count, seed=0):
        """``{field: codes}``: ``count`` vectors uniform over the input space (abstract)."""
        raise NotImplementedError

    def random_inputs(self, count, seed=0):
        """``{field: codes}``: ``count`` random vectors, most where the output is non-zero
        (abstract)."""
        raise NotImplementedError

    def exhaustive_blocks(self, rows=1 << 20):
        """Every input vector, as ``{field: codes}`` blocks of about ``rows`` vectors
        (abstract)."""
        raise NotImplementedError

    # Provided.

    @property
    def exhaustive_count(self):
        """How many input vectors the whole input space has."""
        count = 1
        for fmt in self.input_formats.values():
            count *= fmt.max_code - fmt.min_code + 1
        return count

    def check_inputs(self, inputs, name="inputs"):
        """``inputs`` as int64 arrays of equal length, each checked against its format.

        Raises
        ------
        ValueError
            If a field is missing or unknown, a code lies outside its format, or the arrays
            differ in length.
        """
        if not isinstance(inputs, dict):
            raise TypeError(f"{name} must be a dict of field -> codes, not "
                            f"{type(inputs).__name__}")
        formats = self.input_formats
        if set(inputs) != set(formats):
            raise ValueError(f"{name} must have the fields {', '.join(formats)} of the "
                             f"{self.kind} unit, not {', '.join(map(str, inputs)) or 'none'}")
        checked = {field: check_codes(np.asarray(inputs[field]).reshape(-1), fmt,
                                      f"{name}[{field!r}]")
                   for field, fmt in formats.items()}
        lengths = {len(codes) for codes in checked.values()}
        if len(lengths) > 1:
            raise ValueError(f"{name} must have fields of equal length, not "
                             f"{ {field: len(codes) for field, codes in checked.items()} }")
        return checked

    def evaluate(self, inputs, *, threads=None):
        """The bit-accurate outputs: ``{field: int64 codes}`` for ``{field: codes}`` inputs;
        ``threads`` caps the threads of a model that uses several (default: the cores).

        Raises
        ------
        ValueError
            As :meth:`check_inputs`.
        """
        return self._evaluate(self.check_inputs(inputs), threads)

    def output_format(self):
        """The format of the only output; raises ValueError for a unit with several."""
        formats = self.output_formats
        if len(formats) != 1:
            raise ValueError(f"the {self.kind} unit has {len(formats)} outputs, not one")
        return next(iter(formats.values()))

    def format_dict(self):
        """``{field: {"signed", "word_bits", "frac_bits"}}`` of every port field."""
        return {field: _format_dict(fmt) for field, fmt in
                {**self.input_formats, **self.output_formats}.items()}


def _format_dict(fmt):
    if not isinstance(fmt, FixedFormat):
        raise TypeError(f"a port format must be a FixedFormat, not {type(fmt).__name__}")
    return {"signed": fmt.signed, "word_bits": fmt.word_bits, "frac_bits": fmt.frac_bits}
