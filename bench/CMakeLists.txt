# Benchmarks are added with the solvers they measure.
