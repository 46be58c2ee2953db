"""Many learners on one chip: the multi-learner barrel (:mod:`hdl.multi.loop`), its lanes
side by side (:mod:`hdl.multi.lanes`), a learner's context between rounds
(:mod:`hdl.multi.context`), the round's last stage (:mod:`hdl.multi.last_stage`) and the TD
update cut in two for the pipeline (:mod:`hdl.multi.td_split`)."""
