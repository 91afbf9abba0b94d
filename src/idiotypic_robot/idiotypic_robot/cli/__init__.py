"""The `idiotypic` command: one module per sub-command group, each with `register(subparsers)`."""
