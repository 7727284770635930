"""Subcommands of `qspse`: one module each, with HELP, add_arguments(parser) and run(args)."""
