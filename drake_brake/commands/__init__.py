"""The `drake-brake` commands, above the library: one module per command, and the CLI that
dispatches to them. Nothing in the library imports from here."""
