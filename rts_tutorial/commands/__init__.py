"""The commands of ``python -m rts_tutorial``: each a config dataclass, a spec of its options and a run.

- :mod:`~rts_tutorial.commands.options`     argument types that explain themselves; the output-directory check
- :mod:`~rts_tutorial.commands.arguments`   how a field appears on the command line; the options commands share
- :mod:`~rts_tutorial.commands.generate`    the parser generated from a spec; the config, flags and command line back
- :mod:`~rts_tutorial.commands.specs`       the pipeline's command configs and specs (declarations only)
- :mod:`~rts_tutorial.commands.defender_specs` the defender commands' configs and specs (declarations only)
- :mod:`~rts_tutorial.commands.study_specs` the studies' command configs and specs (declarations only)
- :mod:`~rts_tutorial.commands.pipeline`    ``train-victim``, ``select-checkpoints``, ``ship-victims``, ``seal-data``,
  ``train-pool``, ``ship-pool``, ``train-defenders``, ``train-baselines``
- :mod:`~rts_tutorial.commands.evaluate`    ``evaluate``
- :mod:`~rts_tutorial.commands.studies`     ``reproduce``, ``ablate``, ``stress``, ``bench``

Each spec names the function that runs it (:attr:`~rts_tutorial.commands.generate.Spec.run`); the specs'
``SPECS`` tables make :data:`rts_tutorial.cli.COMMANDS`, the one list of commands.
"""
