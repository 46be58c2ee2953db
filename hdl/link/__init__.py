"""The board link's gateware: the UART (:mod:`hdl.link.uart`), the framing shared with the
host (:mod:`hdl.link.framing`, plain Python), the frame receiver, the host link around the
learner (:mod:`hdl.link.brain`, :mod:`hdl.link.host_link`) and the board tops
(:mod:`hdl.link.board_top`)."""
