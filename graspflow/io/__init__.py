"""Readers of real recording formats and the artifact store: the only code that touches files."""
