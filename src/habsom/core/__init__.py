"""What every habsom model is built from: the model protocol, habituation, readouts, inputs.

Nothing here imports a model; each model under :mod:`habsom.models` imports from here.

- :mod:`habsom.core.protocol`: the model protocols (:class:`~habsom.core.protocol.NoveltyModel`
  is the core, tunable and persistable ones together; pictures and neighbourhoods are
  optional) and the :class:`~habsom.core.protocol.Trace` record;
- :mod:`habsom.core.batch`: ``process`` and ``trace`` for a model that writes one batch hook;
- :mod:`habsom.core.params`: how a model declares its parameters, as one table that drives
  validation, the CLI's ``--param``, the adapters and the docs;
- :mod:`habsom.core.picture`: a model's map layout and the pieces models draw it with;
- :mod:`habsom.core.habituation`: Stanley's habituable synapse (parameters and kernel);
- :mod:`habsom.core.readout`: how a winner's efficacy and distance become a novelty;
- :mod:`habsom.core.inputs`: the input limit and the checks every model applies to a scan;
- :mod:`habsom.core.seeds`: a model's random generator from its seed.
"""
