"""The command line: the shared parser and option types (:mod:`model.cli.options`), the
parser of ``python -m model`` (:mod:`model.cli.parser`) and its commands
(:mod:`model.cli.commands`)."""
