"""General helpers: geometry, parsing, trees, paths."""
