"""The learner core (:class:`hdl.core.learner_core.LearnerCore`) and its parts, one
component per file: the Q-table, argmax, the step and update datapaths, the R-rate counter,
the RP correlator and memory, the LFSR, the PPC visit counters, the controller and the
bursts; :mod:`hdl.core.interface` holds the core's layouts, error codes and burst costs."""
