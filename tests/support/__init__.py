"""Code shared by the tests that is not part of the package (the translator's semantics laws)."""
