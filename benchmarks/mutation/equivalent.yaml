# Mutants no test can tell from the original, each with the reason.
# function: the mutated function's name (as in benchmarks/results/mutation.json);
# changed: the mutated line(s), as the survivor lists them; reason: why it is equivalent.
[]
