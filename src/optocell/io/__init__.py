"""Input/output at the edges: atomic writes, TOML configs, result tables, field files."""
