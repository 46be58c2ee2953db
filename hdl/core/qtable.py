"""The Q-table memory: one row of four action values read at once."""

from amaranth.hdl import Module, signed, unsigned
from amaranth.lib import data, memory, wiring
from amaranth.lib.wiring import In, Out

__all__ = ["QTable", "row_layout"]


def row_layout(params):
    """A Q row: the values of the four actions, signed ``q_width`` bits each."""
    return data.ArrayLayout(signed(params.q_width), params.n_actions)


class QTable(wiring.Component):
    """``n_states`` rows of four signed Q values, one memory bank per action.

    The banks share the address, so a whole row is read at once, and each has its own write
    enable, so one entry or a whole row is written at once. The read is synchronous and
    transparent: a row read on the clock a write lands returns the written values.
    Contents after power-up are not relied on: the core clears the table by logic.

    Attributes
    ----------
    rd_addr, rd_en : In
        Row to read; the read happens on the clock where ``rd_en`` is high and ``rd_data``
        holds it until the next such clock.
    rd_data : Out(row_layout)
    wr_addr : In
        Row to write.
    wr_en : In(4)
        One bit per action: which entries of ``wr_data`` are written.
    wr_data : In(row_layout)
    rb_addr, rb_data : In, Out
        Read-back port for inspection (synchronous, always enabled).
    ahead_addr, ahead_data : In, Out
        ``ahead`` combinational read ports (present when ``ahead > 0``): ``ahead_data[i]``
        is row ``ahead_addr[i]`` as the table holds it on this clock, before its write.

    Parameters
    ----------
    params : model.params.Params
    ahead : int
        Combinational read ports, for the core's look-ahead reads.
    """

    def __init__(self, params, ahead=0):
        self.n_states = params.n_states
        self.q_width = params.q_width
        self.ahead = ahead
        row = row_layout(params)
        ports = {}
        if ahead:
            ports = {"ahead_addr": In(data.ArrayLayout(unsigned(params.state_bits), ahead)),
                     "ahead_data": Out(data.ArrayLayout(row, ahead))}
        super().__init__({**ports,
            "rd_addr": In(range(self.n_states)),
            "rd_en": In(1),
            "rd_data": Out(row),
            "wr_addr": In(range(self.n_states)),
            "wr_en": In(params.n_actions),
            "wr_data": In(row),
            "rb_addr": In(range(self.n_states)),
            "rb_data": Out(row),
        })

    def elaborate(self, platform):
        m = Module()
        for a in range(len(self.wr_en)):
            bank = memory.Memory(shape=signed(self.q_width), depth=self.n_states, init=[])
            m.submodules[f"bank{a}"] = bank
            wp = bank.write_port()
            rp = bank.read_port(transparent_for=(wp,))
            rb = bank.read_port()
            m.d.comb += [
                wp.addr.eq(self.wr_addr), wp.en.eq(self.wr_en[a]), wp.data.eq(self.wr_data[a]),
                rp.addr.eq(self.rd_addr), rp.en.eq(self.rd_en), self.rd_data[a].eq(rp.data),
                rb.addr.eq(self.rb_addr), self.rb_data[a].eq(rb.data),
            ]
            for i in range(self.ahead):
                port = bank.read_port(domain="comb")
                m.d.comb += [port.addr.eq(self.ahead_addr[i]),
                             self.ahead_data[i][a].eq(port.data)]
        return m
