"""The typer command line: the app (main), the commands (batch_commands, results_commands,
data_commands, import_commands), their shared arguments (args), the progress bar (progress) and
the Rerun viewer process (viewer). Thin: it parses, calls the pipeline and prints.
"""
