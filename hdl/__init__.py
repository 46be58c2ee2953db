"""The hardware, as Amaranth components generated from one :class:`model.params.Params`:
the learner core and its parts (:mod:`hdl.core`), the maze world and the closed loop
(:mod:`hdl.world`), the multi-learner barrel (:mod:`hdl.multi`) and the board link
(:mod:`hdl.link`). It describes circuits and runs no tools (those are :mod:`flow`'s)."""
