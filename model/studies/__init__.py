"""The experiments and analyses of the golden model: the paper's figures, the sweeps, the
claims and their verdicts, the study of the open choices, the random source's study and the
plots."""
