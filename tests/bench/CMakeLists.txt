# Benchmarks: not tests. Each prints its figures and its ratio to a baseline measured in the same
# run; CI only runs a tiny input of each (label "bench").
