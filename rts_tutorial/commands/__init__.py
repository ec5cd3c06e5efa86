"""The commands of ``python -m rts_tutorial``: each a config dataclass, a spec of its options and a run.

- :mod:`~rts_tutorial.commands.options`     argument types that explain themselves; the output-directory check
- :mod:`~rts_tutorial.commands.generate`    the parser generated from a spec; the config, flags and command line back
- :mod:`~rts_tutorial.commands.specs`       the pipeline's command configs and specs (declarations only)
- :mod:`~rts_tutorial.commands.study_specs` the studies' command configs and specs (declarations only)
- :mod:`~rts_tutorial.commands.pipeline`    ``train-victim``, ``select-checkpoints``, ``ship-victims``, ``seal-data``,
  ``train-defenders``
- :mod:`~rts_tutorial.commands.evaluate`    ``evaluate``
- :mod:`~rts_tutorial.commands.studies`     ``reproduce``, ``ablate``, ``stress``, ``bench``

The one registry pairing each spec with its run is :data:`rts_tutorial.cli.COMMANDS`.
"""
