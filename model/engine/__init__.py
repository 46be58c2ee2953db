"""The model's engines: ways of running the golden model's learners and worlds that give the
scalar model's (:mod:`model.learner`, :mod:`model.world`) results bit for bit, faster: the
lockstep batches, many runs at once over numpy arrays (:mod:`model.engine.batch`), and the
compiled engine, numba kernels (:mod:`model.engine.compiled`)."""
