"""CLI plug-in sub-commands: each module defines register(subparsers)."""
