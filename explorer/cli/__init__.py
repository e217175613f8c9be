"""The ``explorer`` command line, one module per subcommand."""
