# Benchmarks (Google Benchmark or benchmark programs). Not run by the test suite.
