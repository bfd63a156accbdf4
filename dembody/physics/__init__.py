"""physics layer of dembody (see docs/architecture.md)."""
