"""The Amaranth learner core: one component per file, each generated from model.params.Params."""
