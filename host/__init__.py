"""The host side of the board link: the frame codec (:mod:`host.codec`), the driver over a
serial port (:mod:`host.link`), a Gymnasium adapter (:mod:`host.gym_adapter`) and the
command line (``python -m host``). It reads the framing from :mod:`hdl.link.framing` and
imports nothing of the hardware's tool chain."""
