"""What every habsom model is built from: the model protocol, habituation, readouts, inputs.

Nothing here imports a model; each model under :mod:`habsom.models` imports from here.

- :mod:`habsom.core.protocol`: the :class:`~habsom.core.protocol.NoveltyModel` protocol and
  the :class:`~habsom.core.protocol.Trace` record;
- :mod:`habsom.core.habituation`: Stanley's habituable synapse (parameters and kernel);
- :mod:`habsom.core.readout`: how a winner's efficacy and distance become a novelty;
- :mod:`habsom.core.inputs`: the input limit and the checks every model applies to a scan.
"""
