"""CLI command modules. Each defines click commands and a ``COMMANDS`` list."""
