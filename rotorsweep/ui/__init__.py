"""What the user sees: the command line, terminal tables and progress bars, plots."""
