"""Code the tests and benchmarks share that is not part of the package."""
